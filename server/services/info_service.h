#pragma once
// anacal.v1.InfoService: what this server is (versions, build), how it is configured (estimator
// defaults, PSF, cosmology, shear convention, limits, allowed roots) and how it is doing
// (uptime, requests served). Everything is read from the ServiceEnv at call time.
#include "anacal/v1/info.grpc.pb.h"
#include "service_env.h"

namespace anacal::server {

class InfoServiceImpl final : public anacal::v1::InfoService::Service {
 public:
  explicit InfoServiceImpl(const ServiceEnv& env) : env_(env) {}

  grpc::Status GetServerInfo(grpc::ServerContext* context, const anacal::v1::GetServerInfoRequest* request,
                             anacal::v1::ServerInfo* response) override;

 private:
  const ServiceEnv& env_;
};

// The pieces of ServerInfo, separately testable.
anacal::v1::BuildInfo build_info();
// Every effective settings value as a card: key "fpfs.snr_min", value as text, the dump's comment.
std::vector<anacal::v1::HeaderCard> settings_cards(const config::Settings& settings);
anacal::v1::Cosmology default_cosmology();
std::string instance_id();  // host:pid

}  // namespace anacal::server
