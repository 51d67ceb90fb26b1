// InfoService through an in-process channel: every part of ServerInfo is filled from the env.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include <filesystem>

#include "anacal/config/config_builder.h"
#include "anacal/core/version.h"
#include "info_service.h"

namespace anacal::server {
namespace {

TEST(InfoService, ReportsTheEnvironment) {
  ServiceEnv env;
  config::ConfigBuilder b;
  b.add_override("snr_min=10");
  env.default_settings = b.build();
  env.default_settings_sha256 = config::settings_sha256(env.default_settings);
  env.psf_description = "moffat fwhm=0.8 beta=2.5";
  env.paths = PathPolicy({std::filesystem::temp_directory_path()});
  env.admission = std::make_shared<Admission>(3, 7, 3);
  env.cpus = 3;
  env.config_sha256 = std::string(64, 'a');
  env.features = {"info", "upload"};
  env.limits.max_pixels = 12345;
  env.requests_served->store(41);

  InfoServiceImpl service(env);
  grpc::ServerBuilder builder;
  builder.RegisterService(&service);
  auto server = builder.BuildAndStart();
  ASSERT_TRUE(server);
  auto stub = anacal::v1::InfoService::NewStub(server->InProcessChannel(grpc::ChannelArguments()));
  grpc::ClientContext ctx;
  anacal::v1::ServerInfo info;
  ASSERT_TRUE(stub->GetServerInfo(&ctx, {}, &info).ok());

  EXPECT_EQ(info.api_version(), "anacal.v1");
  EXPECT_EQ(info.build().server_version(), core::product_version());
  EXPECT_EQ(info.build().git_sha(), core::git_revision());
  EXPECT_FALSE(info.build().grpc_version().empty());
  EXPECT_FALSE(info.build().cfitsio_version().empty());
  EXPECT_EQ(info.config_sha256(), env.config_sha256);
  EXPECT_EQ(info.settings_sha256(), env.default_settings_sha256);
  EXPECT_EQ(info.psf_description(), env.psf_description);
  EXPECT_EQ(info.estimator_preset(), "anacal071");
  EXPECT_EQ(info.settings_yaml(), config::dump_yaml(env.default_settings, true));
  bool found_snr = false, found_fwhm = false;
  for (const auto& card : info.estimator_settings()) {
    if (card.key() == "fpfs.snr_min") {
      found_snr = true;
      EXPECT_EQ(card.value(), "10");
      EXPECT_EQ(card.kind(), anacal::v1::HeaderCard::KIND_INT);
      EXPECT_NE(card.comment().find("S/N"), std::string::npos) << card.comment();
    }
    if (card.key() == "observation.psf.fwhm") {
      found_fwhm = true;
      EXPECT_EQ(card.kind(), anacal::v1::HeaderCard::KIND_DOUBLE);
    }
  }
  EXPECT_TRUE(found_snr);
  EXPECT_TRUE(found_fwhm);
  EXPECT_EQ(info.cosmology().name(), "planck18");
  EXPECT_DOUBLE_EQ(info.cosmology().h0(), 67.66);
  EXPECT_DOUBLE_EQ(info.cosmology().om0(), 0.30966);
  EXPECT_EQ(info.cosmology().m_nu(), "0 0 0.06");
  EXPECT_EQ(info.shear_convention(), anacal::v1::SHEAR_CONVENTION_GALSIM_PIXEL);
  EXPECT_EQ(info.shear_convention_text(), core::kShearConvention);
  EXPECT_EQ(info.limits().max_pixels(), 12345);
  EXPECT_EQ(info.limits().max_concurrent_jobs(), 3);
  EXPECT_EQ(info.limits().max_queued_jobs(), 7);
  EXPECT_EQ(info.limits().max_message_bytes(), 8 << 20);
  EXPECT_EQ(info.limits().chunk_bytes(), 1 << 20);
  ASSERT_EQ(info.features_size(), 2);
  EXPECT_EQ(info.features(1), "upload");
  EXPECT_EQ(info.threads(), 3);
  ASSERT_EQ(info.allowed_roots_size(), 1);
  EXPECT_EQ(info.allowed_roots(0), std::filesystem::canonical(std::filesystem::temp_directory_path()).string());
  EXPECT_NE(info.instance_id().find(':'), std::string::npos);
  EXPECT_GE(info.uptime_s(), 0);
  EXPECT_EQ(info.requests_served(), 41);
  server->Shutdown();
}

}  // namespace
}  // namespace anacal::server

#include "services.h"

namespace anacal::server {
namespace {

TEST(ServiceCatalog, NamesOfTheRegisteredServices) {
  ServiceEnv env;
  std::vector<std::unique_ptr<grpc::Service>> services;
  services.push_back(std::make_unique<InfoServiceImpl>(env));
  EXPECT_EQ(service_names(services), std::vector<std::string>{"anacal.v1.InfoService"});
  const auto features = service_features(services, env);
  EXPECT_NE(std::find(features.begin(), features.end(), "info"), features.end());
  EXPECT_EQ(std::find(features.begin(), features.end(), "server_path"), features.end());  // no allowed roots
  // The daemon's own list: every service it registers has a name.
  grpc::ServerBuilder builder;
  std::vector<std::unique_ptr<grpc::Service>> all;
  register_services(builder, env, all);
  const auto names = service_names(all);
  EXPECT_EQ(names.size(), all.size());
  EXPECT_EQ(names.front(), "anacal.v1.InfoService");
}

}  // namespace
}  // namespace anacal::server
