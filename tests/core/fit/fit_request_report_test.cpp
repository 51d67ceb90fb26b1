// The request layer the CLI and the server share: run_profile_fit equals fit_profile with the
// options spelled out, option texts are checked with messages naming the option, the galaxy model
// must match the profile's bins, and the reports carry the documented keys. Also the two NFW area
// averages (core/fit's and core/analysis') side by side.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "anacal/analysis/model.h"
#include "anacal/core/error.h"
#include "anacal/fit/fit_report.h"
#include "anacal/fit/fit_request.h"
#include "anacal/fit/integration.h"

namespace anacal::fit {
namespace {

ProfileFitRequest mock_request() {
  ProfileFitRequest r;
  for (int b = 0; b < 15; ++b) {
    r.data.theta_lo.push_back(15.0 + 32.0 * b);
    r.data.theta_hi.push_back(15.0 + 32.0 * (b + 1));
  }
  r.data.g_t.resize(15);
  AreaAverageNfwModel(NfwScaling(0.25, 1.0), r.data.theta_lo, r.data.theta_hi).predict(15.0, 3.95, r.data.g_t);
  for (double g : r.data.g_t) r.data.sigma.push_back(0.003 + 0.05 * g);
  r.data.source = r.profile_label = "mock.csv";
  r.z_lens = 0.25, r.z_source = 1.0;
  r.walkers = 16, r.steps = 600, r.burn = 200, r.seed = 7, r.threads = 2;
  return r;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST(ProfileFitRequest, RunEqualsFitProfileWithTheSameOptions) {
  ProfileFitRequest r = mock_request();
  r.concentration = "fixed:3.95";
  const FitSummary a = run_profile_fit(r);
  ProfileFitOptions o;
  o.mode = ConcentrationMode::kFixed;
  o.fixed_concentration = 3.95;
  o.sampler.walkers = 16, o.sampler.steps = 600, o.sampler.burn = 200, o.sampler.seed = 7, o.sampler.threads = 2;
  o.arcsec_per_mpc = NfwScaling(0.25, 1.0).arcsec_per_mpc();
  const AreaAverageNfwModel model(NfwScaling(0.25, 1.0), r.data.theta_lo, r.data.theta_hi);
  const FitSummary b = fit_profile(r.data, model, o);
  EXPECT_EQ(a.log10_mass.median, b.log10_mass.median);
  EXPECT_EQ(a.log10_mass.best_fit, b.log10_mass.best_fit);
  EXPECT_EQ(a.chi2, b.chi2);
  EXPECT_EQ(a.concentration_model, "fixed:3.95");
  EXPECT_NEAR(a.log10_mass.best_fit, 15.0, 1e-4);
}

TEST(ProfileFitRequest, OptionTextsAreChecked) {
  ProfileFitRequest r = mock_request();
  r.z_lens = -1;
  EXPECT_NE(error_of([&] { check_fit_settings(r); }).find("--z-lens must be finite and > 0"), std::string::npos);
  r = mock_request();
  r.z_source = 0.2;
  EXPECT_NE(error_of([&] { check_fit_settings(r); }).find("--z-source must be finite and > --z-lens"), std::string::npos);
  r = mock_request();
  r.concentration = "fixed:abc";
  EXPECT_NE(error_of([&] { run_profile_fit(r); }).find("--concentration fixed:C needs a finite C > 0"), std::string::npos);
  r.concentration = "loose";
  EXPECT_NE(error_of([&] { check_fit_settings(r); }).find("--concentration must be free, fixed:C or relation"),
            std::string::npos);
  r = mock_request();
  r.model = "galaxies";  // without nodes
  EXPECT_NE(error_of([&] { run_profile_fit(r); }).find("needs the forward-model nodes"), std::string::npos);
  r.model = "other";
  EXPECT_NE(error_of([&] { check_fit_settings(r); }).find("--model must be"), std::string::npos);
  r = mock_request();
  r.rmin_mpc = 0.2, r.rmin_arcsec = 40;
  EXPECT_NE(error_of([&] { check_fit_settings(r); }).find("exclude each other"), std::string::npos);
}

TEST(ProfileFitRequest, GalaxyModelMustMatchTheBins) {
  ProfileFitRequest r = mock_request();
  r.model = "galaxies";
  r.optimize_only = true;
  r.galaxy_model_label = "mock.csv.model";
  std::vector<double> lo = r.data.theta_lo, hi = r.data.theta_hi;
  r.galaxy_model = analysis::ProfileModel::area_average(lo, hi);
  const FitSummary s = run_profile_fit(r);  // the analysis area average as a node model
  EXPECT_NEAR(s.log10_mass.best_fit, 15.0, 1e-4);
  lo.pop_back(), hi.pop_back();
  r.galaxy_model = analysis::ProfileModel::area_average(lo, hi);
  EXPECT_NE(error_of([&] { run_profile_fit(r); }).find("mock.csv.model: the model file has 14 bins, mock.csv has 15"),
            std::string::npos);
  lo = r.data.theta_lo, hi = r.data.theta_hi;
  hi[3] += 1;
  lo[4] += 1;
  r.galaxy_model = analysis::ProfileModel::area_average(lo, hi);
  EXPECT_NE(error_of([&] { run_profile_fit(r); }).find("bin 3 edges differ from mock.csv"), std::string::npos);
}

TEST(FitReport, JsonHasTheDocumentedKeysAndNotes) {
  ProfileFitRequest r = mock_request();
  r.covariance_label = "";
  const FitSummary s = run_profile_fit(r);
  const std::string j = fit_summary_json(s, r, {{"covariance_source", "sigma"}});
  for (const char* key : {"log10_mass", "concentration", "best_fit", "chi2", "dof", "acceptance", "autocorr_time",
                          "converged", "usable", "message", "priors", "profile", "version", "covariance_source",
                          "median", "p16", "p84"})
    EXPECT_NE(j.find(std::string("\"").append(key).append("\": ")), std::string::npos) << key;
  EXPECT_NE(j.find("\"covariance\": null,\n  \"covariance_source\": \"sigma\",\n  \"seconds\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"profile\": \"mock.csv\""), std::string::npos);
  EXPECT_NE(j.find("\"constants\": \"lenstronomy\""), std::string::npos);
  EXPECT_EQ(j.rfind("{\n  \"log10_mass\": {\n    \"median\": ", 0), 0u) << j.substr(0, 80);
  EXPECT_EQ(j.back(), '\n');
  const std::string text = fit_summary_text(s, {{"covariance_source", "sigma"}});
  EXPECT_EQ(text, s.brief_report() + "  covariance_source: sigma\n");
  EXPECT_EQ(fit_summary_text(s), s.brief_report());
}

TEST(FitReport, BiasReports) {
  const std::vector<double> g = {0.0, 0.02, 0.05, 0.1, 0.2}, sig(5, 0.001);
  std::vector<double> m;
  for (double x : g) m.push_back(-0.001 + 0.845 * x * x + (x == 0.05 ? 0.0005 : 0.0));
  const BiasFitSummary b = fit_shear_bias(g, m, sig, "bias.csv");
  const std::string j = bias_fit_json(b, false, "bias.csv"), jr = bias_fit_json(b, true, "bias.csv");
  for (const char* key : {"a", "b", "sigma_a", "sigma_b", "covariance", "chi2", "dof", "points", "usable", "table"})
    EXPECT_NE(j.find(std::string("\"").append(key).append("\": ")), std::string::npos) << key;
  EXPECT_NE(j.find("\"absolute_sigma\": true"), std::string::npos);
  EXPECT_NE(jr.find("\"absolute_sigma\": false"), std::string::npos);
  EXPECT_NE(j, jr);  // the scaled covariance
  EXPECT_NE(bias_fit_text(b, false).find("covariance absolute sigma\n"), std::string::npos);
  EXPECT_NE(bias_fit_text(b, true).find("scaled by chi2/dof"), std::string::npos);
  EXPECT_EQ(bias_fit_text(b, false).rfind("a ", 0), 0u);
}

// The two area averages share their nodes (core/analysis' grid); they differ only by the NFW
// table (the fit's ~1e-14 Lagrange table, the profile model's ~1e-11 spline).
TEST(AreaAverages, FitAndAnalysisShareNodes) {
  ProfileFitRequest r = mock_request();
  const NfwScaling scaling(0.25, 1.0);
  const AreaAverageNfwModel fit_model(scaling, r.data.theta_lo, r.data.theta_hi);
  const AnalysisProfileModel analysis_model(scaling, analysis::ProfileModel::area_average(r.data.theta_lo, r.data.theta_hi));
  double worst = 0;
  for (double lm : {14.0, 14.5, 15.0, 15.3})
    for (double c : {2.0, 4.0, 8.0}) {
      std::vector<double> a(15), b(15);
      fit_model.predict(lm, c, a);
      analysis_model.predict(lm, c, b);
      for (int k = 0; k < 15; ++k) worst = std::max(worst, std::abs(a[k] / b[k] - 1));
    }
  EXPECT_LT(worst, 5e-11);
  RecordProperty("worst_relative_difference", std::to_string(worst));
  std::printf("fit vs analysis area average: worst relative difference %.3g\n", worst);
}

}  // namespace
}  // namespace anacal::fit

namespace anacal::fit {
namespace {

// A resampled covariance is divided by the Hartlap factor (K - p - 2)/(K - 1), p counting the
// bins that survive the scale cut (not all bins), and K <= p + 2 is refused naming the source.
TEST(HartlapCorrection, DividesByTheFactorOfTheBinsFitted) {
  ProfileFitRequest r = mock_request();
  const std::size_t n = r.data.g_t.size();
  r.data.covariance.assign(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) r.data.covariance[i * n + i] = 1e-4 * (1 + i);
  const std::vector<double> raw = r.data.covariance;
  ProfileFitRequest all = r;
  EXPECT_DOUBLE_EQ(apply_hartlap_correction(all, 40, "cov.csv"), (40.0 - 15 - 2) / 39);
  for (std::size_t i = 0; i < n * n; ++i) EXPECT_EQ(all.data.covariance[i], raw[i] / ((40.0 - 15 - 2) / 39));
  // A cut at 150": the bins with theta_lo >= 150 are 5..14 (10 bins).
  ProfileFitRequest cut = r;
  cut.rmin_arcsec = 150;
  EXPECT_DOUBLE_EQ(apply_hartlap_correction(cut, 40, "cov.csv"), (40.0 - 10 - 2) / 39);
  ProfileFitRequest few = r;
  EXPECT_NE(error_of([&] { apply_hartlap_correction(few, 17, "cov.csv"); })
                .find("cov.csv over 17 units cannot be inverted for the 15 bins fitted"),
            std::string::npos);
  EXPECT_EQ(few.data.covariance, raw);  // untouched when refused
  EXPECT_DOUBLE_EQ(apply_hartlap_correction(few, 18, "cov.csv"), 1.0 / 17);
}

}  // namespace
}  // namespace anacal::fit
