// FitService: the request conversion and reports against a mocked core, and the real core over
// loopback (results identical to calling core/fit and core/cov directly).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "anacal/cov/covariance_request.h"
#include "anacal/fit/fit_report.h"
#include "fit_service.h"
#include "proto_convert.h"
#include "service_fixture.h"

namespace anacal::server {
namespace {

using namespace anacal::server::testing;
using ::testing::_;

class MockFitCore : public FitCore {
 public:
  MOCK_METHOD(fit::FitSummary, fit_profile, (const fit::ProfileFitRequest&), (override));
  MOCK_METHOD(cov::CovarianceResult, covariance, (const cov::CovarianceRequest&), (override));
  MOCK_METHOD(fit::BiasFitSummary, fit_bias,
              (std::span<const double>, std::span<const double>, std::span<const double>, const std::string&), (override));
};

// The report without its timing line (the only part that differs between two runs).
std::string untimed(const std::string& text) {
  std::string out, line;
  std::istringstream in(text);
  while (std::getline(in, line))
    if (line.rfind("  time:", 0) != 0) out += line + "\n";
  return out;
}

// A smooth 1/theta profile in the paper's 15 bins.
v1::FitProfileRequest profile_request() {
  v1::FitProfileRequest r;
  r.set_request_id("fit-1");
  auto* p = r.mutable_profile();
  p->set_source("profile.csv");
  for (int i = 0; i < 15; ++i) {
    const double lo = 15 + 32 * i, hi = lo + 32;
    p->add_theta_lo(lo);
    p->add_theta_hi(hi);
    p->add_g_t(2.0 / (0.5 * (lo + hi)) + 0.001);
    p->add_sigma(0.004);
  }
  r.set_z_lens(0.25);
  r.set_z_source(1.0);
  r.set_walkers(8);
  r.set_steps(300);
  r.set_burn(100);
  r.set_seed(5);
  r.set_threads(1);
  return r;
}

fit::FitSummary fake_summary() {
  fit::FitSummary s;
  s.usable = true;
  s.converged = true;
  s.message = "ok";
  s.concentration_model = "free";
  s.log10_mass.name = "log10_mass";
  s.log10_mass.best_fit = 14.7;
  s.concentration.name = "concentration";
  s.concentration.best_fit = 4.1;
  s.chi2 = 12.5;
  s.dof = 13;
  s.bins_used = {2, 3, 4};
  s.walkers = 8;
  return s;
}

class FitServiceTest : public ServiceFixture<FitServiceImpl, v1::FitService> {
 protected:
  void SetUp() override {
    make_test_env("fit");
    core = std::make_shared<MockFitCore>();
    serve(std::make_unique<FitServiceImpl>(*env, core));
    connect_in_process();
  }
  std::shared_ptr<MockFitCore> core;
};

TEST_F(FitServiceTest, ProfileFitGetsTheCliRequestAndReturnsTheCliReports) {
  fit::ProfileFitRequest seen;
  EXPECT_CALL(*core, fit_profile(_)).WillOnce([&](const fit::ProfileFitRequest& r) {
    seen = r;
    return fake_summary();
  });
  auto req = profile_request();
  req.set_concentration(v1::CONCENTRATION_MODE_FIXED);
  req.set_fixed_concentration(3.95);
  grpc::ClientContext ctx;
  v1::FitProfileResponse resp;
  const auto st = stub->FitProfile(&ctx, req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(seen.concentration, "fixed:3.95");
  EXPECT_EQ(seen.profile_label, "profile.csv");
  EXPECT_EQ(seen.data.g_t.size(), 15u);
  EXPECT_EQ(seen.walkers, 8);
  EXPECT_EQ(seen.burn, 100);
  EXPECT_EQ(seen.threads, 1);
  EXPECT_EQ(resp.request_id(), "fit-1");
  EXPECT_DOUBLE_EQ(resp.log10_mass().best_fit(), 14.7);
  EXPECT_EQ(resp.bins_used_size(), 3);
  EXPECT_EQ(resp.text(), fit::fit_summary_text(fake_summary()));
  EXPECT_EQ(resp.json(), fit::fit_summary_json(fake_summary(), seen));

  // fit catalog's extra report lines come back in both reports.
  EXPECT_CALL(*core, fit_profile(_)).WillOnce(::testing::Return(fake_summary()));
  auto* note = req.add_notes();
  note->set_key("catalog");
  note->set_value("cat.fits");
  grpc::ClientContext c2;
  ASSERT_TRUE(stub->FitProfile(&c2, req, &resp).ok());
  const fit::ReportNotes notes = {{"catalog", "cat.fits"}};
  EXPECT_EQ(resp.text(), fit::fit_summary_text(fake_summary(), notes));
  EXPECT_EQ(resp.json(), fit::fit_summary_json(fake_summary(), seen, notes));
  EXPECT_THAT(resp.text(), ::testing::HasSubstr("cat.fits"));
}

TEST_F(FitServiceTest, InlineCovarianceIsCheckedAndLabelled) {
  fit::ProfileFitRequest seen;
  EXPECT_CALL(*core, fit_profile(_)).WillOnce([&](const fit::ProfileFitRequest& r) {
    seen = r;
    return fake_summary();
  });
  auto req = profile_request();
  req.mutable_profile()->clear_sigma();
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < 15; ++j) req.mutable_covariance()->add_values(i == j ? 1.6e-5 : 0.0);
  req.set_covariance_label("cov.csv");
  grpc::ClientContext ctx;
  v1::FitProfileResponse resp;
  ASSERT_TRUE(stub->FitProfile(&ctx, req, &resp).ok());
  EXPECT_EQ(seen.covariance_label, "cov.csv");
  EXPECT_EQ(seen.data.covariance.size(), 225u);
  EXPECT_EQ(seen.data.source, "profile.csv with cov.csv");

  req.mutable_covariance()->mutable_values()->RemoveLast();
  grpc::ClientContext ctx2;
  const auto st = stub->FitProfile(&ctx2, req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), ::testing::HasSubstr("covariance"));
}

TEST_F(FitServiceTest, BadSettingsAndPathsMapToTheirCodes) {
  EXPECT_CALL(*core, fit_profile(_)).Times(0);
  auto req = profile_request();
  req.set_z_source(0.1);  // behind the lens
  grpc::ClientContext c1;
  v1::FitProfileResponse resp;
  EXPECT_EQ(stub->FitProfile(&c1, req, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  req = profile_request();
  req.set_covariance_server_path("/etc/passwd");
  grpc::ClientContext c2;
  EXPECT_EQ(stub->FitProfile(&c2, req, &resp).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  req.set_covariance_server_path((base / "root" / "missing.csv").string());
  grpc::ClientContext c3;
  EXPECT_EQ(stub->FitProfile(&c3, req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(FitServiceTest, BiasFitReportsAsTheCli) {
  fit::BiasFitSummary b;
  b.a = 0.001;
  b.b = -0.5;
  b.cov_aa = 1e-6, b.cov_ab = 2e-7, b.cov_bb = 3e-4;
  b.points = 4, b.dof = 2, b.usable = true, b.message = "ok";
  EXPECT_CALL(*core, fit_bias(_, _, _, "bias.csv")).WillOnce(::testing::Return(b));
  v1::FitBiasRequest req;
  req.set_source("bias.csv");
  for (double g : {0.01, 0.02, 0.04, 0.08}) {
    req.add_g_true(g);
    req.add_m(0.001 - 0.5 * g * g);
    req.add_sigma_m(1e-3);
  }
  grpc::ClientContext ctx;
  v1::FitBiasResponse resp;
  ASSERT_TRUE(stub->FitBias(&ctx, req, &resp).ok());
  EXPECT_EQ(resp.text(), fit::bias_fit_text(b, false));
  EXPECT_EQ(resp.json(), fit::bias_fit_json(b, false, "bias.csv"));
  ASSERT_EQ(resp.covariance_size(), 4);
  EXPECT_DOUBLE_EQ(resp.covariance(1), 2e-7);
  req.add_m(0);
  grpc::ClientContext c2;
  EXPECT_EQ(stub->FitBias(&c2, req, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

// ---- the real core over loopback ---------------------------------------------------------------

class FitLoopback : public ServiceFixture<FitServiceImpl, v1::FitService> {
 protected:
  void SetUp() override {
    make_test_env("fitloop");
    serve(std::make_unique<FitServiceImpl>(*env));
    connect_loopback();
  }
};

TEST_F(FitLoopback, ProfileFitEqualsTheCoreFit) {
  const auto req = profile_request();
  grpc::ClientContext ctx;
  v1::FitProfileResponse resp;
  const auto st = stub->FitProfile(&ctx, req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  fit::ProfileFitRequest local = profile_fit_request(req, *env);
  local.threads = 1;
  const fit::FitSummary s = fit::run_profile_fit(local);
  EXPECT_EQ(resp.log10_mass().best_fit(), s.log10_mass.best_fit);
  EXPECT_EQ(resp.log10_mass().median(), s.log10_mass.median);
  EXPECT_EQ(resp.concentration().p84(), s.concentration.p84);
  EXPECT_EQ(resp.chi2(), s.chi2);
  EXPECT_EQ(resp.samples(), static_cast<std::int64_t>(s.samples));
  EXPECT_EQ(untimed(resp.text()), untimed(fit::fit_summary_text(s)));
  EXPECT_GT(resp.log10_mass().best_fit(), 13.0);
}

TEST_F(FitLoopback, CovarianceEqualsTheCoreCovarianceAndFeedsAProfileFit) {
  v1::CovarianceRequest req;
  req.set_richness_lo(120);
  req.set_richness_hi(200);
  req.set_threads(1);
  grpc::ClientContext ctx;
  v1::CovarianceResponse resp;
  const auto st = stub->ComputeCovariance(&ctx, req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  cov::CovarianceRequest local;
  local.threads = 1;
  const cov::CovarianceResult c = cov::run_covariance(local);
  EXPECT_EQ(resp.n(), 15);
  EXPECT_EQ(resp.csv(), cov::covariance_csv(c));
  EXPECT_EQ(resp.json(), cov::covariance_json(c));
  ASSERT_EQ(resp.matrix_size(), 225);
  EXPECT_EQ(resp.matrix(16), c.total[16]);

  auto fit = profile_request();
  fit.mutable_profile()->clear_sigma();
  *fit.mutable_covariance_for() = req;
  fit.set_optimize_only(true);
  grpc::ClientContext c2;
  v1::FitProfileResponse fr;
  const auto st2 = stub->FitProfile(&c2, fit, &fr);
  ASSERT_TRUE(st2.ok()) << st2.error_message();
  fit::ProfileFitRequest lf = profile_fit_request(fit, *env);
  lf.data.covariance = c.total;
  lf.threads = 1;
  EXPECT_EQ(fr.log10_mass().best_fit(), fit::run_profile_fit(lf).log10_mass.best_fit);
}

TEST_F(FitLoopback, BiasFitEqualsTheCoreFit) {
  v1::FitBiasRequest req;
  req.set_source("bias.csv");
  req.set_relative_sigma(true);
  const double g[] = {0.01, 0.02, 0.04, 0.08}, m[] = {0.0012, 0.0007, 0.0001, -0.003}, s[] = {1e-3, 1e-3, 1e-3, 2e-3};
  for (int i = 0; i < 4; ++i) req.add_g_true(g[i]), req.add_m(m[i]), req.add_sigma_m(s[i]);
  grpc::ClientContext ctx;
  v1::FitBiasResponse resp;
  ASSERT_TRUE(stub->FitBias(&ctx, req, &resp).ok());
  const auto local = fit::fit_shear_bias(g, m, s, "bias.csv");
  EXPECT_EQ(resp.a(), local.a);
  EXPECT_EQ(resp.b(), local.b);
  EXPECT_EQ(resp.text(), fit::bias_fit_text(local, true));
  EXPECT_EQ(resp.json(), fit::bias_fit_json(local, true, "bias.csv"));
}

}  // namespace
}  // namespace anacal::server
