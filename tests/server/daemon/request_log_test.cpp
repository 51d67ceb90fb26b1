// The request-log interceptor's client identity: with bearer tokens the handler sees
// `x-anacal-client: token:<digest prefix>` instead of the token; a client cannot pick its own.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include "client_identity.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "request_log.h"

namespace anacal::server {
namespace {

// Records what a handler sees of the call's metadata.
class RecordingHealth final : public grpc::health::v1::Health::Service {
 public:
  grpc::Status Check(grpc::ServerContext* context, const grpc::health::v1::HealthCheckRequest*,
                     grpc::health::v1::HealthCheckResponse* response) override {
    const auto& md = context->client_metadata();
    saw_authorization = md.count("authorization") > 0;
    identity = client_identity(*context);
    response->set_status(grpc::health::v1::HealthCheckResponse::SERVING);
    return grpc::Status::OK;
  }
  bool saw_authorization = false;
  std::string identity;
};

struct Server {
  RecordingHealth service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  explicit Server(bool bearer_tokens) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service);
    std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
    interceptors.push_back(make_request_log_interceptor(nullptr, nullptr, nullptr, bearer_tokens));
    builder.experimental().SetInterceptorCreators(std::move(interceptors));
    server = builder.BuildAndStart();
  }
  ~Server() { server->Shutdown(); }
  void check(const std::vector<std::pair<std::string, std::string>>& metadata) {
    auto stub = grpc::health::v1::Health::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
    grpc::ClientContext ctx;
    for (const auto& [k, v] : metadata) ctx.AddMetadata(k, v);
    grpc::health::v1::HealthCheckResponse resp;
    ASSERT_TRUE(stub->Check(&ctx, {}, &resp).ok());
  }
};

// Protects: the per-client spool quota counts per token, each call its own token (an AuthContext
// property named the connection's first token for every later call), and handlers never see
// the token itself.
TEST(RequestLogIdentity, TokenBecomesTheClientIdentity) {
  Server s(/*bearer_tokens=*/true);
  s.check({{"authorization", "Bearer right-token"}, {"x-anacal-client", "token:spoofed"}});
  EXPECT_FALSE(s.service.saw_authorization);
  EXPECT_EQ(s.service.identity, token_identity("right-token"));
  s.check({{"authorization", "Bearer other-token"}});  // the same connection, another token
  EXPECT_EQ(s.service.identity, token_identity("other-token"));
  EXPECT_EQ(token_identity("right-token").rfind("token:", 0), 0u);
  EXPECT_EQ(token_identity("right-token").size(), 6u + 16u);
}

TEST(RequestLogIdentity, WithoutTokensThePeerHostAndNoSpoofing) {
  Server s(/*bearer_tokens=*/false);
  s.check({{"x-anacal-client", "token:spoofed"}});
  EXPECT_EQ(s.service.identity, "ipv4:127.0.0.1");
}

}  // namespace
}  // namespace anacal::server
