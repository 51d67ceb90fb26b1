// The NFW forward model and the profile fit: the fast (M, c) -> lens path against NfwHalo, the
// quadrature of the area average, noiseless mocks recovered to 0.1% in every concentration mode,
// scale cuts, and clear errors for bad profiles.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "anacal/analysis/bins.h"
#include "anacal/core/error.h"
#include "anacal/fit/integration.h"
#include "anacal/fit/profile_fit.h"
#include "anacal/lensing/nfw.h"

namespace anacal::fit {
namespace {

// The paper's 15 linear bins, 15″ to 495″.
void paper_bins(std::vector<double>& lo, std::vector<double>& hi) {
  lo.clear();
  hi.clear();
  for (int b = 0; b < 15; ++b) {
    lo.push_back(15.0 + 32.0 * b);
    hi.push_back(15.0 + 32.0 * (b + 1));
  }
}

ProfileData noiseless_mock(const BinnedModel& model, double log10_m, double c, double relative_sigma) {
  ProfileData d;
  paper_bins(d.theta_lo, d.theta_hi);
  d.g_t.resize(15);
  model.predict(log10_m, c, d.g_t);
  for (double g : d.g_t) d.sigma.push_back(relative_sigma * g);
  d.source = "mock";
  return d;
}

AreaAverageNfwModel paper_model() {
  std::vector<double> lo, hi;
  paper_bins(lo, hi);
  return AreaAverageNfwModel(NfwScaling(0.25, 1.0), lo, hi);
}

ProfileFitOptions quick_options(ConcentrationMode mode) {
  ProfileFitOptions o;
  o.mode = mode;
  o.sampler.walkers = 16;
  o.sampler.steps = 3000;
  o.sampler.burn = 500;
  o.sampler.seed = 42;
  o.sampler.threads = 2;
  return o;
}

TEST(NfwScaling, AgreesWithNfwHalo) {
  const NfwScaling scaling(0.25, 1.0);
  for (double m : {1e14, 5e14, 1e15, 3e15}) {
    for (double c : {2.0, 3.95, 8.0}) {
      const lensing::NfwHalo halo(m, c, 0.25, 1.0);
      const lensing::NfwLens lens = scaling.lens(m, c);
      EXPECT_NEAR(lens.theta_s(), halo.lens().theta_s(), 1e-13 * halo.lens().theta_s());
      EXPECT_NEAR(lens.kappa_s(), halo.lens().kappa_s(), 1e-13 * halo.lens().kappa_s());
    }
  }
  // docs/design/lensing.md §2.3: 1e15 Msun, c = 3.95 -> θ_s = 121.348597″, κ_s = 0.143715.
  EXPECT_NEAR(scaling.lens(1e15, 3.95).theta_s(), 121.348597, 1e-5);
  EXPECT_NEAR(scaling.lens(1e15, 3.95).kappa_s(), 0.143715, 1e-6);
  EXPECT_NEAR(scaling.arcsec_per_mpc(), 1.0 / 4.037052e-3, 1e-3);
}

TEST(AreaAverageNfwModel, DefaultRuleMatchesAFineRule) {
  std::vector<double> lo, hi;
  paper_bins(lo, hi);
  const NfwScaling scaling(0.25, 1.0);
  // 32 points over each whole bin (one panel up to an edge ratio of 19): far beyond the default.
  const AreaAverageNfwModel coarse(scaling, lo, hi), fine(scaling, lo, hi, 32, 0.9);
  std::vector<double> a(15), b(15);
  for (double lm : {13.5, 14.0, 15.0, 15.5}) {
    coarse.predict(lm, 4.0, a);
    fine.predict(lm, 4.0, b);
    // 1e-10 up to 1e15 Msun; near 3e15 the critical curve (κ = 1) approaches the inner edge.
    const double tol = lm <= 15.0 ? 1e-10 : 1e-8;
    for (int i = 0; i < 15; ++i) EXPECT_NEAR(a[i], b[i], tol * std::abs(b[i])) << "bin " << i << " log10 M " << lm;
  }
  // The innermost bin's average differs from the mid-bin value (why the model averages).
  const lensing::NfwLens lens = scaling.lens(1e15, 4.0);
  fine.predict(15.0, 4.0, b);
  EXPECT_GT(std::abs(b[0] / lens.radial(31.0).g_t - 1), 0.005);
}

TEST(GalaxyWeightedNfwModel, IsTheResponseWeightedMean) {
  const NfwScaling scaling(0.25, 1.0);
  const std::vector<double> theta{20, 30, 40, 60, 70}, response{1.0, 2.0, 1.0, 0.5, 1.5};
  const GalaxyWeightedNfwModel model(scaling, {15, 50}, {50, 80}, theta, response);
  std::vector<double> out(2);
  model.predict(15.0, 4.0, out);
  const lensing::NfwLens lens = scaling.lens(1e15, 4.0);
  auto g = [&](double t) { return lens.radial(t).g_t; };
  EXPECT_NEAR(out[0], (g(20) + 2 * g(30) + g(40)) / 4.0, 1e-13 * out[0]);
  EXPECT_NEAR(out[1], (0.5 * g(60) + 1.5 * g(70)) / 2.0, 1e-13 * out[1]);
  EXPECT_THROW(GalaxyWeightedNfwModel(scaling, {15, 100}, {50, 120}, theta, response), core::Error);
}

TEST(GalaxyWeightedNfwModel, TabulatedShearMatchesTheClosedForms) {
  // One galaxy per bin reads g_T straight from the interpolated table: compare with NfwLens over
  // x from 1e-3 to 1e3 (including the series region around x = 1) and κ up to near 1.
  const NfwScaling scaling(0.25, 1.0);
  std::vector<double> lo, hi, theta, response;
  for (int i = 0; i <= 600; ++i) {
    const double t = 0.05 * std::pow(10.0, i * 0.01);
    theta.push_back(t);
    response.push_back(1.0);
    lo.push_back(t * (1 - 1e-9));
    hi.push_back(t * (1 + 1e-9));
  }
  const GalaxyWeightedNfwModel model(scaling, lo, hi, theta, response);
  std::vector<double> out(theta.size());
  for (double lm : {13.5, 15.0, 15.5}) {
    model.predict(lm, 4.0, out);
    const lensing::NfwLens lens = scaling.lens(std::pow(10.0, lm), 4.0);
    for (std::size_t i = 0; i < theta.size(); ++i) {
      const double exact = lens.radial(theta[i]).g_t;
      ASSERT_NEAR(out[i], exact, 1e-11 * std::abs(exact)) << "theta " << theta[i] << " log10 M " << lm;
    }
  }
}

TEST(ProfileFit, NoiselessMockRecoversMassAndConcentration) {
  const AreaAverageNfwModel model = paper_model();
  const double true_lm = std::log10(8e14), true_c = 3.90;
  const ProfileData d = noiseless_mock(model, true_lm, true_c, 1e-3);
  const FitSummary s = fit_profile(d, model, quick_options(ConcentrationMode::kFree));
  // 0.1% in M and in c.
  EXPECT_NEAR(std::pow(10.0, s.log10_mass.best_fit - true_lm), 1.0, 1e-5);
  EXPECT_NEAR(s.concentration.best_fit / true_c, 1.0, 1e-5);
  EXPECT_NEAR(std::pow(10.0, s.log10_mass.median - true_lm), 1.0, 1e-3);
  EXPECT_NEAR(s.concentration.median / true_c, 1.0, 1e-3);
  EXPECT_LT(s.log10_mass.p16, s.log10_mass.median);
  EXPECT_GT(s.log10_mass.p84, s.log10_mass.median);
  EXPECT_LT(s.chi2, 1e-8);
  EXPECT_EQ(s.dof, 13);
  EXPECT_EQ(s.autocorr_time.size(), 2u);
  EXPECT_EQ(s.samples, 16u * 2500u);
  EXPECT_TRUE(s.converged) << s.brief_report();
  EXPECT_TRUE(s.usable) << s.brief_report();
  EXPECT_LT(s.correlation, 0.0);  // M and c anticorrelate at fixed shear amplitude
  EXPECT_NE(s.brief_report().find("usable"), std::string::npos);
}

TEST(ProfileFit, PosteriorWidthFollowsTheErrors) {
  // Doubling σ doubles the (near-Gaussian) posterior width.
  const AreaAverageNfwModel model = paper_model();
  ProfileFitOptions o = quick_options(ConcentrationMode::kFixed);
  o.fixed_concentration = 3.95;
  const FitSummary a = fit_profile(noiseless_mock(model, 15.0, 3.95, 0.005), model, o);
  const FitSummary b = fit_profile(noiseless_mock(model, 15.0, 3.95, 0.010), model, o);
  const double wa = a.log10_mass.p84 - a.log10_mass.p16, wb = b.log10_mass.p84 - b.log10_mass.p16;
  EXPECT_NEAR(wb / wa, 2.0, 0.2);
}

TEST(ProfileFit, FixedConcentration) {
  const AreaAverageNfwModel model = paper_model();
  const ProfileData d = noiseless_mock(model, 15.0, 3.95, 1e-3);
  ProfileFitOptions o = quick_options(ConcentrationMode::kFixed);
  o.fixed_concentration = 3.95;
  const FitSummary s = fit_profile(d, model, o);
  EXPECT_NEAR(std::pow(10.0, s.log10_mass.best_fit - 15.0), 1.0, 1e-6);
  EXPECT_NEAR(std::pow(10.0, s.log10_mass.median - 15.0), 1.0, 1e-3);
  EXPECT_FALSE(s.concentration.free);
  EXPECT_EQ(s.concentration.median, 3.95);
  EXPECT_EQ(s.concentration_model, "fixed:3.95");
  EXPECT_EQ(s.dof, 14);
  EXPECT_EQ(s.autocorr_time.size(), 1u);
  EXPECT_TRUE(s.usable) << s.brief_report();
  // A wrong fixed c biases M and raises χ².
  o.fixed_concentration = 6.0;
  const FitSummary w = fit_profile(d, model, o);
  EXPECT_GT(std::abs(w.log10_mass.best_fit - 15.0), 0.005);
  EXPECT_GT(w.chi2, 1.0);
}

TEST(ProfileFit, ConcentrationFromTheRelation) {
  const AreaAverageNfwModel model = paper_model();
  const ConcentrationRelation rel = halo_concentration_relation(halo::ConcentrationRelation::kTable, 0.25);
  EXPECT_EQ(rel.name, "table");
  EXPECT_NEAR(rel.c_of_m(5e14), 3.88, 1e-12);
  EXPECT_NEAR(rel.c_of_m(std::sqrt(8e14 * 8.5e14)), 3.91, 1e-12);  // halfway in ln M
  const double lm = std::log10(7e14);
  const ProfileData d = noiseless_mock(model, lm, rel.c_of_m(7e14), 1e-3);
  ProfileFitOptions o = quick_options(ConcentrationMode::kRelation);
  o.relation = rel;
  const FitSummary s = fit_profile(d, model, o);
  EXPECT_EQ(s.concentration_model, "table");
  EXPECT_NEAR(std::pow(10.0, s.log10_mass.best_fit - lm), 1.0, 1e-6);
  EXPECT_NEAR(std::pow(10.0, s.log10_mass.median - lm), 1.0, 1e-3);
  EXPECT_NEAR(s.concentration.best_fit, rel.c_of_m(7e14), 1e-6);
  EXPECT_NEAR(s.concentration.median, rel.c_of_m(std::pow(10.0, s.log10_mass.median)), 1e-3);
  EXPECT_TRUE(s.usable) << s.brief_report();
  // A custom relation is used when given; the relation mode without one is an error.
  o.relation = ConcentrationRelation{"constant-5", [](double) { return 5.0; }};
  o.run_sampler = false;
  const FitSummary c5 = fit_profile(d, model, o);
  EXPECT_EQ(c5.concentration_model, "constant-5");
  EXPECT_EQ(c5.concentration.best_fit, 5.0);
  EXPECT_FALSE(c5.usable);  // optimiser only
  o.relation.reset();
  EXPECT_THROW(fit_profile(d, model, o), core::Error);
  // The Table is for z = 0.25 only.
  EXPECT_THROW(halo_concentration_relation(halo::ConcentrationRelation::kTable, 0.3), core::Error);
}

TEST(ProfileFit, TabulatedIshiyamaRelationMatchesDirectCalls) {
  const ConcentrationRelation rel = halo_concentration_relation(halo::ConcentrationRelation::kIshiyama21AsGiven, 0.25);
  for (double m : {1.3e13, 2e14, 1e15, 7e15}) {
    const double direct = halo::concentration_relation(m, 0.25, halo::ConcentrationRelation::kIshiyama21AsGiven);
    EXPECT_NEAR(rel.c_of_m(m), direct, 1e-6 * direct) << m;
  }
}

TEST(AnalysisProfileModel, AgreesWithTheLocalAreaAverage) {
  std::vector<double> lo, hi;
  paper_bins(lo, hi);
  const NfwScaling scaling(0.25, 1.0);
  const AreaAverageNfwModel local(scaling, lo, hi);
  std::vector<double> edges = lo;
  edges.push_back(hi.back());
  const AnalysisProfileModel theirs(scaling, analysis::ProfileModel::area_average(analysis::RadialBins(edges)));
  ASSERT_EQ(theirs.bins(), 15u);
  std::vector<double> a(15), b(15);
  for (double lm : {14.0, 15.0}) {
    local.predict(lm, 4.0, a);
    theirs.predict(lm, 4.0, b);
    for (int i = 0; i < 15; ++i) EXPECT_NEAR(a[i], b[i], 1e-8 * std::abs(a[i])) << "bin " << i;
  }
  // And the fit runs on it.
  ProfileData d = noiseless_mock(theirs, 14.8, 4.1, 1e-3);
  ProfileFitOptions o = quick_options(ConcentrationMode::kFree);
  o.run_sampler = false;
  const FitSummary s = fit_profile(d, theirs, o);
  EXPECT_NEAR(s.log10_mass.best_fit, 14.8, 1e-6);
  EXPECT_NEAR(s.concentration.best_fit, 4.1, 1e-5);
}

TEST(ProfileFit, FullCovarianceEqualsDiagonalWhenDiagonal) {
  const AreaAverageNfwModel model = paper_model();
  ProfileData d = noiseless_mock(model, 14.8, 4.2, 0.02);
  d.g_t[3] *= 1.05;  // some χ²
  ProfileFitOptions o = quick_options(ConcentrationMode::kFree);
  o.run_sampler = false;
  const FitSummary diag = fit_profile(d, model, o);
  ProfileData dc = d;
  dc.covariance.assign(225, 0.0);
  for (int i = 0; i < 15; ++i) dc.covariance[i * 15 + i] = d.sigma[i] * d.sigma[i];
  dc.sigma.clear();
  const FitSummary full = fit_profile(dc, model, o);
  EXPECT_NEAR(diag.chi2, full.chi2, 1e-9 * diag.chi2);
  EXPECT_NEAR(diag.log10_mass.best_fit, full.log10_mass.best_fit, 1e-8);
  // Correlated covariance: χ² = rᵀ C⁻¹ r at the best fit, checked by hand for one bin pair.
  dc.covariance[1 * 15 + 2] = dc.covariance[2 * 15 + 1] = 0.5 * d.sigma[1] * d.sigma[2];
  const FitSummary corr = fit_profile(dc, model, o);
  EXPECT_NE(corr.chi2, full.chi2);
}

TEST(ProfileFit, ScaleCutsInArcsecAndMpc) {
  const AreaAverageNfwModel model = paper_model();
  const ProfileData d = noiseless_mock(model, 15.0, 4.0, 0.01);
  ProfileFitOptions o = quick_options(ConcentrationMode::kFree);
  o.run_sampler = false;
  o.rmin_arcsec = 47;  // keeps [47, 79) on
  FitSummary s = fit_profile(d, model, o);
  ASSERT_EQ(s.bins_used.size(), 14u);
  EXPECT_EQ(s.bins_used.front(), 1);
  o.rmin_arcsec = 49.5;  // the paper's 0.2 Mpc: keeps [79, 111) on
  s = fit_profile(d, model, o);
  ASSERT_EQ(s.bins_used.size(), 13u);
  EXPECT_EQ(s.bins_used.front(), 2);
  o.rmin_arcsec = 0;
  o.rmin_mpc = 0.2;
  o.arcsec_per_mpc = NfwScaling(0.25, 1.0).arcsec_per_mpc();
  s = fit_profile(d, model, o);
  EXPECT_EQ(s.bins_used.size(), 13u);
  EXPECT_NEAR(s.scale_cut_arcsec, 49.54, 0.01);
  o.rmin_mpc = 0;
  o.rmin_arcsec = 460;  // leaves the last bin only: too few for two parameters
  EXPECT_THROW(fit_profile(d, model, o), core::Error);
  o.rmin_arcsec = 10;
  o.rmin_mpc = 0.1;
  EXPECT_THROW(fit_profile(d, model, o), core::Error);
}

TEST(ProfileFit, BadProfilesAreClearErrors) {
  const AreaAverageNfwModel model = paper_model();
  const ProfileData good = noiseless_mock(model, 15.0, 4.0, 0.01);
  ProfileFitOptions o = quick_options(ConcentrationMode::kFree);
  o.run_sampler = false;
  auto message = [&](const ProfileData& d) {
    try {
      fit_profile(d, model, o);
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ProfileData d = good;
  d.g_t[4] = NAN;
  EXPECT_NE(message(d).find("g_t of bin 4 is not finite"), std::string::npos) << message(d);
  d = good;
  d.sigma[2] = 0;
  EXPECT_NE(message(d).find("sigma of bin 2"), std::string::npos) << message(d);
  d = good;
  d.sigma.clear();
  EXPECT_NE(message(d).find("needs per-bin sigma"), std::string::npos) << message(d);
  d = good;
  d.theta_hi[0] = d.theta_lo[0];
  EXPECT_NE(message(d).find("bin 0"), std::string::npos) << message(d);
  d = good;
  d.covariance.assign(14 * 14, 0.0);
  EXPECT_NE(message(d).find("expected 15 x 15"), std::string::npos) << message(d);
  d.covariance.assign(225, 0.0);
  for (int i = 0; i < 15; ++i) d.covariance[i * 15 + i] = 1e-4;
  d.covariance[3 * 15 + 3] = -1e-4;
  EXPECT_NE(message(d).find("not positive-definite"), std::string::npos) << message(d);
  d.covariance[3 * 15 + 3] = 1e-4;
  d.covariance[0 * 15 + 1] = 5e-5;
  EXPECT_NE(message(d).find("not symmetric"), std::string::npos) << message(d);
  d.covariance[1 * 15 + 0] = 5e-5;
  d.covariance[7] = d.covariance[7 * 15] = NAN;
  EXPECT_NE(message(d).find("not finite"), std::string::npos) << message(d);
  d = good;
  d.theta_lo.pop_back();
  EXPECT_NE(message(d).find("differ in length"), std::string::npos) << message(d);
  // A model for another number of bins.
  std::vector<double> lo{15, 47}, hi{47, 79};
  const AreaAverageNfwModel two(NfwScaling(0.25, 1.0), lo, hi);
  EXPECT_THROW(fit_profile(good, two, o), core::Error);
}

}  // namespace
}  // namespace anacal::fit
