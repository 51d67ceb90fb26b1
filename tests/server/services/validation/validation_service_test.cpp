// ValidationService in process (127.0.0.1:0): a unit's result text is the local core's, bad
// configurations are INVALID_ARGUMENT, the proto conversion mirrors the structs.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include "anacal/core/error.h"
#include "anacal/v1/validate.grpc.pb.h"
#include "tiny_configs.h"
#include "anacal/proto_convert/validation.h"
#include "validation_service.h"

namespace {

using namespace anacal;
using anacal::testing::tiny_cluster;
using anacal::testing::tiny_constant_shear;
using anacal::testing::without_timings;

class InProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    env_.admission = std::make_shared<server::Admission>(2, 8, 2);
    env_.cpus = 2;
    service_ = std::make_unique<server::ValidationServiceImpl>(env_);
    grpc::ServerBuilder b;
    int port = 0;
    b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    b.RegisterService(service_.get());
    server_ = b.BuildAndStart();
    ASSERT_GT(port, 0);
    stub_ = v1::ValidationService::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  }
  void TearDown() override { server_->Shutdown(); }

  server::ServiceEnv env_;
  std::unique_ptr<server::ValidationServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::ValidationService::Stub> stub_;
};

TEST_F(InProcess, ConstantShearGroupIsTheLocalGroup) {
  const validation::ConstantShearConfig c = tiny_constant_shear(3);
  v1::ConstantShearGroupRequest req;
  *req.mutable_config() = proto_convert::to_proto(c);
  req.set_group(1);
  req.set_threads(1);
  v1::ValidationUnitResult res;
  grpc::ClientContext ctx;
  const grpc::Status st = stub_->RunConstantShearGroup(&ctx, req, &res);
  ASSERT_TRUE(st.ok()) << st.error_message();

  const validation::GroupRunner local(c);
  const validation::GroupResult mine = local.run(1, validation::entries_of(c), 2);
  EXPECT_EQ(res.fingerprint(), validation::fingerprint(c));
  EXPECT_EQ(res.file_name(), validation::group_file_name(1));
  EXPECT_EQ(without_timings(res.result_text()), without_timings(validation::format_group(mine)));
  const validation::GroupResult theirs = validation::parse_group(res.result_text(), "response");
  ASSERT_EQ(theirs.entries.size(), mine.entries.size());
  for (std::size_t i = 0; i < mine.entries.size(); ++i) EXPECT_EQ(theirs.entries[i], mine.entries[i]);
  EXPECT_EQ(res.threads(), 1);
  EXPECT_GT(res.timings().total_s(), 0);
}

TEST_F(InProcess, ClusterRealisationIsTheLocalUnit) {
  const validation::ClusterValidationConfig c = tiny_cluster(2);
  v1::ClusterRealisationRequest req;
  *req.mutable_config() = proto_convert::to_proto(c);
  req.set_mass(2e15);
  req.set_mode(v1::VALIDATION_LENS_MODE_NO_KAPPA);
  req.set_realisation(1);
  v1::ValidationUnitResult res;
  grpc::ClientContext ctx;
  const grpc::Status st = stub_->RunClusterRealisation(&ctx, req, &res);
  ASSERT_TRUE(st.ok()) << st.error_message();

  validation::ClusterRealisationResult mine =
      validation::run_cluster_unit(c, {0, 1, validation::ClusterLensMode::kNoKappa}, 1);
  validation::ClusterRealisationResult theirs = validation::parse_cluster_result(res.result_text(), c, "response");
  EXPECT_EQ(res.fingerprint(), validation::cluster_fingerprint(c));
  EXPECT_EQ(res.file_name(), validation::cluster_result_file_name(2e15, validation::ClusterLensMode::kNoKappa, 1));
  EXPECT_EQ(theirs.members, mine.members);
  EXPECT_EQ(theirs.seed, mine.seed);
  // Apart from the timings, the text is the local file's byte for byte.
  theirs.simulate_seconds = mine.simulate_seconds = 0;
  theirs.measure_seconds = mine.measure_seconds = 0;
  EXPECT_EQ(validation::format_cluster_result(theirs), validation::format_cluster_result(mine));
}

TEST_F(InProcess, BadConfigurationsAreInvalidArgument) {
  auto shear = [&](v1::ConstantShearGroupRequest req) {
    v1::ValidationUnitResult res;
    grpc::ClientContext ctx;
    return stub_->RunConstantShearGroup(&ctx, req, &res);
  };
  v1::ConstantShearGroupRequest good;
  *good.mutable_config() = proto_convert::to_proto(tiny_constant_shear(3));
  {
    auto r = good;
    r.mutable_config()->set_groups(0);
    const grpc::Status st = shear(r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  {
    auto r = good;
    r.set_group(3);
    const grpc::Status st = shear(r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("group"), std::string::npos) << st.error_message();
  }
  {
    auto r = good;
    r.mutable_config()->clear_fpfs_settings();  // no estimator settings at all
    const grpc::Status st = shear(r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("fpfs_settings"), std::string::npos) << st.error_message();
  }
  {
    auto r = good;
    r.mutable_config()->mutable_fpfs_settings()->set_npix(7);  // odd: --set's check, naming the field
    const grpc::Status st = shear(r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("config.fpfs_settings.npix"), std::string::npos) << st.error_message();
  }
  {
    auto r = good;
    r.mutable_config()->set_populations(0, v1::VALIDATION_POPULATION_UNSPECIFIED);
    const grpc::Status st = shear(r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("populations"), std::string::npos) << st.error_message();
  }
  {
    EXPECT_EQ(shear(v1::ConstantShearGroupRequest()).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  v1::ClusterRealisationRequest cr;
  *cr.mutable_config() = proto_convert::to_proto(tiny_cluster(2));
  cr.set_mass(1e15);  // not in the config
  cr.set_mode(v1::VALIDATION_LENS_MODE_EXACT);
  v1::ValidationUnitResult res;
  {
    grpc::ClientContext ctx;
    EXPECT_EQ(stub_->RunClusterRealisation(&ctx, cr, &res).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  cr.set_mass(2e15);
  cr.set_realisation(2);
  {
    grpc::ClientContext ctx;
    EXPECT_EQ(stub_->RunClusterRealisation(&ctx, cr, &res).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  cr.set_realisation(0);
  cr.mutable_config()->set_size(-1);
  {
    grpc::ClientContext ctx;
    EXPECT_EQ(stub_->RunClusterRealisation(&ctx, cr, &res).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
}

}  // namespace
