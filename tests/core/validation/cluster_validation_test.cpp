// The cluster validation on tiny fields (400 x 400 px, a 2e15 Msun halo, low noise): resuming,
// sharding and merging give the same sums bit for bit, the 90-degree twin is the same scene turned
// about the halo (so its tangential profile repeats the first member's; it does not cancel
// tangential shape noise), and the no-kappa mode shows no response trend with kappa.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <unistd.h>

#include "anacal/core/error.h"
#include "anacal/validation/cluster_validation.h"

namespace anacal::validation {
namespace {

namespace fs = std::filesystem;

ClusterValidationConfig tiny_config() {
  ClusterValidationConfig c;
  c.haloes = {{2e15, 4.0}};
  c.realisations = 4;
  c.modes = {ClusterLensMode::kExact, ClusterLensMode::kNoKappa};
  c.size = 400;
  c.noise_sigma = 0.1;
  c.seed = 7;
  c.bin_edges_arcsec = {8, 20, 29, 38};
  c.kappa_edges = {0, 0.15, 0.2, 0.3, 0.5, 1.0};
  c.rmin_mpc = {0.0, 0.1};
  c.cut_radii_mpc = {0.1};  // 24.7 arcsec: inside the bin [20, 29)
  c.reference_rmin_mpc = 0.1;
  return c;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("anacal_cluster_validation_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

class ClusterValidationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    full_dir_ = new fs::path(fresh_dir("full"));
    ClusterRunOptions o;
    o.results_dir = full_dir_->string();
    o.threads = 2;
    report_ = run_cluster_validation(tiny_config(), o);
    full_ = new std::vector<ClusterRealisationResult>(load_cluster_results(tiny_config(), o.results_dir));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*full_dir_);
    delete full_dir_;
    delete full_;
  }
  static fs::path* full_dir_;
  static ClusterRunReport report_;
  static std::vector<ClusterRealisationResult>* full_;
};
fs::path* ClusterValidationTest::full_dir_ = nullptr;
ClusterRunReport ClusterValidationTest::report_;
std::vector<ClusterRealisationResult>* ClusterValidationTest::full_ = nullptr;

void expect_same_sums(const std::vector<ClusterRealisationResult>& a, const std::vector<ClusterRealisationResult>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].realisation, b[i].realisation);
    EXPECT_EQ(a[i].mode, b[i].mode);
    EXPECT_EQ(a[i].seed, b[i].seed);
    EXPECT_TRUE(a[i].members == b[i].members) << "realisation " << a[i].realisation;
  }
}

// Equal, NaN included (a bin without sources in some leave-one-out stack has no error).
void expect_same(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) {
    EXPECT_TRUE(std::isnan(a) && std::isnan(b)) << a << " vs " << b;
  } else {
    EXPECT_EQ(a, b);
  }
}

void expect_same_summary(const ClusterValidationSummary& a, const ClusterValidationSummary& b) {
  ASSERT_EQ(a.haloes.size(), b.haloes.size());
  for (std::size_t h = 0; h < a.haloes.size(); ++h) {
    ASSERT_EQ(a.haloes[h].profile.size(), b.haloes[h].profile.size());
    for (std::size_t k = 0; k < a.haloes[h].profile.size(); ++k) {
      expect_same(a.haloes[h].profile[k].g_t, b.haloes[h].profile[k].g_t);
      expect_same(a.haloes[h].profile[k].g_t_err, b.haloes[h].profile[k].g_t_err);
      expect_same(a.haloes[h].profile[k].m, b.haloes[h].profile[k].m);
    }
    ASSERT_EQ(a.haloes[h].fits.size(), b.haloes[h].fits.size());
    for (std::size_t k = 0; k < a.haloes[h].fits.size(); ++k) {
      expect_same(a.haloes[h].fits[k].stack_log10_mass, b.haloes[h].fits[k].stack_log10_mass);
      EXPECT_EQ(a.haloes[h].fits[k].realisation_mass_bias, b.haloes[h].fits[k].realisation_mass_bias);
    }
  }
  expect_same(a.bias_b, b.bias_b);
}

TEST_F(ClusterValidationTest, FullRunStoresEveryUnit) {
  EXPECT_EQ(report_.computed, 8);
  EXPECT_EQ(report_.resumed, 0);
  ASSERT_EQ(full_->size(), 8u);
  for (const auto& r : *full_) {
    EXPECT_GT(r.members[0].detections, 20);
    EXPECT_GT(r.members[1].detections, 20);
    EXPECT_EQ(r.members[0].sources, r.members[1].sources);  // the twin has the same galaxies
  }
  for (const auto& e : fs::directory_iterator(*full_dir_)) EXPECT_EQ(e.path().extension(), ".json") << e.path();
}

TEST_F(ClusterValidationTest, ResumeGivesIdenticalNumbers) {
  const fs::path dir = fresh_dir("resume");
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(*full_dir_)) fs::copy_file(e.path(), dir / e.path().filename());
  const ClusterValidationConfig c = tiny_config();
  // One file lost, one cut short (as by a crash of a non-atomic writer).
  fs::remove(dir / cluster_result_file_name(2e15, ClusterLensMode::kExact, 1));
  const fs::path cut = dir / cluster_result_file_name(2e15, ClusterLensMode::kNoKappa, 3);
  fs::resize_file(cut, fs::file_size(cut) / 2);
  ClusterRunOptions o;
  o.results_dir = dir.string();
  o.threads = 1;  // results do not depend on the thread count
  const ClusterRunReport rep = run_cluster_validation(c, o);
  EXPECT_EQ(rep.computed, 2);
  EXPECT_EQ(rep.resumed, 6);
  EXPECT_EQ(rep.replaced_corrupt, 1);
  const auto resumed = load_cluster_results(c, dir.string());
  expect_same_sums(*full_, resumed);
  expect_same_summary(summarise_cluster_validation(c, *full_), summarise_cluster_validation(c, resumed));
  fs::remove_all(dir);
}

TEST_F(ClusterValidationTest, ShardsUnionEqualsTheFullRun) {
  const fs::path dir = fresh_dir("shards");
  const ClusterValidationConfig c = tiny_config();
  int computed = 0;
  for (int i = 0; i < 3; ++i) {  // three "servers", one directory each
    ClusterRunOptions o;
    o.results_dir = (dir / std::to_string(i)).string();
    o.shard_index = i;
    o.shard_count = 3;
    o.threads = 1;
    computed += run_cluster_validation(c, o).computed;
  }
  EXPECT_EQ(computed, 8);
  fs::create_directories(dir / "merged");
  for (int i = 0; i < 3; ++i)
    for (const auto& e : fs::directory_iterator(dir / std::to_string(i))) fs::copy_file(e.path(), dir / "merged" / e.path().filename());
  const auto merged = load_cluster_results(c, (dir / "merged").string());
  expect_same_sums(*full_, merged);
  expect_same_summary(summarise_cluster_validation(c, *full_), summarise_cluster_validation(c, merged));
  fs::remove_all(dir);
}

TEST_F(ClusterValidationTest, ExactModeStacksEveryRealisationIntoAPositiveProfile) {
  // That the validation's (scene) twin keeps each galaxy's intrinsic e_T, and the shape twin
  // flips it, is tested per source in tests/core/sim/twin_test.cpp (Twin.*).
  const auto s = summarise_cluster_validation(tiny_config(), *full_);
  ASSERT_EQ(s.haloes.size(), 2u);
  const ClusterHaloSummary& h = s.haloes[0];
  EXPECT_EQ(h.mode, ClusterLensMode::kExact);
  EXPECT_EQ(h.realisations, 4);
  for (const ClusterProfileBin& b : h.profile) {
    EXPECT_GT(b.g_t, 0);
    EXPECT_GT(b.g_true, 0.05);
  }
}

TEST_F(ClusterValidationTest, NoKappaResponseHasNoKappaTrend) {
  const auto s = summarise_cluster_validation(tiny_config(), *full_);
  ASSERT_EQ(s.haloes.size(), 2u);
  const ClusterHaloSummary& nk = s.haloes[1];
  ASSERT_EQ(nk.mode, ClusterLensMode::kNoKappa);
  ASSERT_TRUE(std::isfinite(nk.response_kappa.slope_err));
  EXPECT_LT(std::fabs(nk.response_kappa.slope), 3 * nk.response_kappa.slope_err)
      << nk.response_kappa.slope << " +- " << nk.response_kappa.slope_err;
  EXPECT_TRUE(nk.fits.empty());  // no NFW fit of shear-only fields
  // The pooled line of each mode: usable, and flat without kappa.
  ASSERT_TRUE(s.response_model[1].usable);
  ASSERT_TRUE(std::isfinite(s.response_model[1].slope_err));
  EXPECT_LT(std::fabs(s.response_model[1].slope), 3 * s.response_model[1].slope_err);
  EXPECT_EQ(s.response_model[0].units, 4);
  const ClusterHaloSummary& ex = s.haloes[0];
  EXPECT_FALSE(ex.fits.empty());
  ASSERT_EQ(ex.fits.size(), 12u);  // {per-bin, global, smooth} x {c fixed, c free} x 2 cuts
  EXPECT_EQ(ex.fits[0].response, "per-bin");
  EXPECT_EQ(ex.fits[0].concentration, "fixed");
  EXPECT_TRUE(ex.fits[0].stack_usable) << ex.fits[0].stack_message;
  EXPECT_EQ(ex.fits[0].realisations_fitted, 4);
  EXPECT_TRUE(std::isfinite(ex.fits[0].mean_mass_bias_err));
  // The model ratio at the annuli's NFW kappa (inner [8, 20) arcsec above the outer [29, 38)).
  EXPECT_GT(ex.kappa_inner, ex.kappa_outer);
  ASSERT_TRUE(std::isfinite(ex.response_ratio_model_err));
  EXPECT_NEAR(ex.response_ratio_model, s.response_model[0].ratio(ex.kappa_inner, ex.kappa_outer), 1e-15);
}

TEST_F(ClusterValidationTest, ScaleCutIsMadePerGalaxy) {
  // The paper excludes source galaxies inside R_min. A cut inside a bin (0.1 Mpc = 24.77" in
  // [20, 29)) keeps that bin's galaxies at R >= R_min: the fit starts at the cut with exactly the
  // stored sums beyond it (a rule keeping whole bins with lo >= R_min would start at 29").
  const ClusterValidationConfig c = tiny_config();
  const std::vector<double> stored = stored_profile_edges(c);
  ASSERT_EQ(stored.size(), 5u);
  EXPECT_NEAR(stored[2], 24.77, 0.01);  // 0.1 Mpc at z = 0.25
  const auto s = summarise_cluster_validation(c, *full_);
  const ClusterHaloSummary& h = s.haloes[0];
  ASSERT_EQ(h.profile.size(), 3u);  // the table keeps the configured bins
  EXPECT_EQ(h.profile[1].theta_lo, 20);
  std::int64_t beyond_cut = 0, all = 0;
  for (const auto& r : *full_)
    if (r.mode == ClusterLensMode::kExact)
      for (const auto& m : r.members)
        for (std::size_t b = 0; b < m.profile.size(); ++b) {
          all += m.profile.bin(b).count;
          if (b >= 2) beyond_cut += m.profile.bin(b).count;
        }
  const MassFit& uncut = h.fits[0];
  const MassFit& cut = h.fits[1];
  ASSERT_EQ(cut.rmin_mpc, 0.1);
  EXPECT_EQ(uncut.sources_used, all);
  EXPECT_DOUBLE_EQ(cut.first_bin_lo_arcsec, stored[2]);
  EXPECT_EQ(cut.sources_used, beyond_cut);
  EXPECT_EQ(cut.bins_used, 2);
  EXPECT_LT(beyond_cut, all - h.profile[0].n_sources);  // part of [20, 29) is cut
  EXPECT_TRUE(cut.stack_usable) << cut.stack_message;
  EXPECT_NE(cut.stack_mass_bias, uncut.stack_mass_bias);
  // A cut between stored edges cannot be made per galaxy: refused, naming the remedy.
  ClusterValidationConfig bad = c;
  bad.rmin_mpc = {0.07};
  try {
    validate_config(bad);
    FAIL() << "a cut between stored edges was accepted";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cut_radii_mpc"), std::string::npos) << e.what();
  }
}

TEST_F(ClusterValidationTest, StackFitsHaveRealisationErrors) {
  // With >= 3 realisations every usable stack fit has a jackknife error and a bootstrap spread
  // over the realisations, the same order of size (both estimate the scatter of the stack).
  const auto s = summarise_cluster_validation(tiny_config(), *full_);
  const MassFit& f = s.haloes[0].fits[0];
  ASSERT_TRUE(f.stack_usable) << f.stack_message;
  ASSERT_TRUE(std::isfinite(f.stack_mass_bias_err));
  ASSERT_TRUE(std::isfinite(f.stack_mass_bias_boot_err));
  EXPECT_GT(f.stack_mass_bias_err, 0);
  EXPECT_LT(f.stack_mass_bias_boot_err, 3 * f.stack_mass_bias_err);
  EXPECT_GT(f.stack_mass_bias_boot_err, f.stack_mass_bias_err / 3);
  EXPECT_NE(s.haloes[0].covariance.find("analytic"), std::string::npos);
}

TEST(ClusterValidationDesign, NoiseCancellingOddProfileCancelsShapeNoise) {
  // The noise-cancelling design: 4 images per realisation (shape twins x +-gamma, shared noise).
  // The odd part (Σe(+) - Σe(-))/(ΣR(+) + ΣR(-)) cancels the intrinsic shapes and the pixel noise,
  // so the mass from it scatters far less over the realisations than the paper's estimator on the
  // +gamma images of the same fields (measured: 4x less; a design that cancelled nothing would give
  // about the same). Both estimators are reported, the odd one is the headline, the files hold 4
  // members, and the even part is consistent with no additive bias.
  ClusterValidationConfig c;
  c.haloes = {{1e15, 3.95}};
  c.realisations = 4;
  c.modes = {ClusterLensMode::kExact};
  c.design = ClusterDesign::kNoiseCancelling;
  c.size = 600;
  c.noise_sigma = 0.1;
  c.seed = 7;
  c.bin_edges_arcsec = {20, 35, 50, 60};
  c.cut_radii_mpc = {};
  c.rmin_mpc = {0.0};
  c.bootstrap_resamples = 20;
  ClusterValidationConfig scene = c;
  scene.design = ClusterDesign::kScene;
  EXPECT_NE(cluster_fingerprint(c), cluster_fingerprint(scene));
  const fs::path dir = fresh_dir("cancelling");
  ClusterRunOptions o;
  o.results_dir = dir.string();
  o.threads = 2;
  run_cluster_validation(c, o);
  const auto results = load_cluster_results(c, o.results_dir);
  ASSERT_EQ(results.size(), 4u);
  for (const auto& r : results) {
    ASSERT_EQ(r.members.size(), 4u);
    for (const auto& m : r.members) EXPECT_EQ(m.sources, r.members[0].sources);  // one scene
  }
  const auto s = summarise_cluster_validation(c, results);
  ASSERT_EQ(s.haloes.size(), 2u);
  const ClusterHaloSummary& paper = s.haloes[0];
  const ClusterHaloSummary& odd = s.haloes[1];
  EXPECT_EQ(paper.estimator, "paper");
  EXPECT_EQ(odd.estimator, "odd");
  EXPECT_FALSE(paper.headline);
  EXPECT_TRUE(odd.headline);
  EXPECT_EQ(paper.images, 8);
  EXPECT_EQ(odd.images, 16);
  EXPECT_EQ(s.images_used, 16);
  EXPECT_EQ(s.realisations_used, 4);
  // fits: {per-bin, global, smooth} x {fixed, free} x 1 cut; [2] = global response, c fixed.
  ASSERT_EQ(odd.fits.size(), 6u);
  const MassFit& fo = odd.fits[2];
  const MassFit& fp = paper.fits[2];
  ASSERT_EQ(fo.response, "global");
  ASSERT_TRUE(fo.stack_usable && fp.stack_usable) << fo.stack_message << " / " << fp.stack_message;
  EXPECT_LT(fo.stack_mass_bias_err, 0.5 * fp.stack_mass_bias_err) << fo.stack_mass_bias_err << " vs " << fp.stack_mass_bias_err;
  // [4] = the smooth response R(θ) = a + b ln θ of the stack, c fixed: usable, and each bin's
  // g_t with it divides the same Σe_T by the model's response instead of the bin's own.
  ASSERT_EQ(odd.fits[4].response, "smooth");
  EXPECT_TRUE(odd.fits[4].stack_usable) << odd.fits[4].stack_message;
  ASSERT_TRUE(odd.smooth_response.usable);
  for (const ClusterProfileBin& pb : odd.profile) {
    ASSERT_TRUE(std::isfinite(pb.g_t_smooth));
    const double model_r = pb.g_t / pb.g_t_smooth * pb.r_t;  // Σe/(n R_model) vs Σe/(n r_t)
    EXPECT_NEAR(model_r, odd.smooth_response.at(pb.theta_mean), 0.25 * pb.r_t) << pb.theta_lo;
  }
  for (std::size_t b = 0; b < odd.profile.size(); ++b) {
    const ClusterProfileBin& pb = odd.profile[b];
    EXPECT_GT(pb.g_t, 0);
    ASSERT_TRUE(std::isfinite(pb.g_t_even) && std::isfinite(pb.g_t_even_err)) << "bin " << b;
    EXPECT_LT(std::fabs(pb.g_t_even), 4 * pb.g_t_even_err + 1e-3) << "bin " << b;
    EXPECT_TRUE(std::isnan(paper.profile[b].g_t_even));
  }
  bool saw_paper = false, saw_odd = false;
  for (const AcrossMasses& a : s.across_masses) {
    saw_paper |= a.estimator == "paper";
    saw_odd |= a.estimator == "odd";
  }
  EXPECT_TRUE(saw_paper && saw_odd);
  fs::remove_all(dir);
}

TEST_F(ClusterValidationTest, PairedQuantitiesGetPairedErrors) {
  // Global- vs per-bin-response masses and exact vs no-kappa response ratios come from the same
  // realisations (the same galaxies), so their differences are jackknifed together. For the two
  // mass fits of the same fields the paired error is below the two errors added in quadrature
  // (which would count the shared shape noise twice).
  const auto s = summarise_cluster_validation(tiny_config(), *full_);
  const ClusterHaloSummary& ex = s.haloes[0];
  ASSERT_EQ(ex.mode, ClusterLensMode::kExact);
  ASSERT_EQ(ex.global_minus_per_bin.size(), ex.fits.size() / 3);
  ASSERT_EQ(ex.smooth_minus_per_bin.size(), ex.fits.size() / 3);
  const ResponseChoiceDifference& d = ex.global_minus_per_bin[0];
  const MassFit& per_bin = ex.fits[0];
  const MassFit& global = ex.fits[ex.fits.size() / 3];
  ASSERT_EQ(global.response, "global");
  ASSERT_EQ(global.concentration, per_bin.concentration);
  ASSERT_EQ(global.rmin_mpc, per_bin.rmin_mpc);
  EXPECT_DOUBLE_EQ(d.difference, global.stack_mass_bias - per_bin.stack_mass_bias);
  ASSERT_TRUE(std::isfinite(d.difference_err));
  EXPECT_LT(d.difference_err, std::hypot(global.stack_mass_bias_err, per_bin.stack_mass_bias_err));
  EXPECT_EQ(ex.response_pairs, 4);
  const ClusterHaloSummary& nk = s.haloes[1];
  ASSERT_TRUE(std::isfinite(ex.response_ratio_minus_no_kappa_err));
  EXPECT_NEAR(ex.response_ratio_minus_no_kappa,
              ex.response_radius.bins.front().ratio_to_last - nk.response_radius.bins.front().ratio_to_last, 1e-12);
  EXPECT_GT(ex.response_ratio_minus_no_kappa_err, 0);
}

TEST_F(ClusterValidationTest, ResultFileRoundTrip) {
  const ClusterValidationConfig c = tiny_config();
  const ClusterRealisationResult& r = full_->front();
  const std::string text = format_cluster_result(r);
  const ClusterRealisationResult back = parse_cluster_result(text, c, "memory");
  EXPECT_EQ(format_cluster_result(back), text);
  EXPECT_TRUE(back.members[0] == r.members[0]);
  try {
    parse_cluster_result(text.substr(0, text.size() / 3), c, "cut.json");
    FAIL() << "a truncated file parsed";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kDataLoss);
    EXPECT_NE(std::string(e.what()).find("cut.json"), std::string::npos);
  }
}

TEST_F(ClusterValidationTest, AnotherConfigurationIsRefused) {
  ClusterValidationConfig other = tiny_config();
  other.noise_sigma = 0.2;
  EXPECT_NE(cluster_fingerprint(other), cluster_fingerprint(tiny_config()));
  ClusterRunOptions o;
  o.results_dir = full_dir_->string();
  try {
    run_cluster_validation(other, o);
    FAIL() << "results of another configuration were reused";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kFailedPrecondition);
  }
}

TEST(ClusterValidationUnits, AcrossMassesIsMeanScatterAndErrorOfTheMassBiases) {
  auto halo = [](double mass, ClusterLensMode mode, double bias, bool usable) {
    ClusterHaloSummary h;
    h.mass = mass;
    h.mode = mode;
    MassFit f;
    f.response = "per-bin";
    f.concentration = "fixed";
    f.rmin_mpc = 0.2;
    f.stack_usable = usable;
    f.stack_mass_bias = bias;
    f.realisations_fitted = 3;
    f.mean_mass_bias = 2 * bias;
    f.stack_mass_bias_boot_err = bias;  // weights 1/bias^2
    h.fits.push_back(f);
    return h;
  };
  const std::vector<ClusterHaloSummary> haloes = {
      halo(1e14, ClusterLensMode::kExact, 0.01, true), halo(1e14, ClusterLensMode::kNoKappa, 0.5, true),
      halo(5e14, ClusterLensMode::kExact, 0.03, true), halo(1e15, ClusterLensMode::kExact, 0.05, true),
      halo(2e15, ClusterLensMode::kExact, 9.0, false)};  // not usable: left out of the stack statistics
  const std::vector<AcrossMasses> a = across_masses(haloes);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].response, "per-bin");
  EXPECT_EQ(a[0].masses, 3);
  EXPECT_NEAR(a[0].mean_bias, 0.03, 1e-15);
  EXPECT_NEAR(a[0].bias_scatter, 0.02, 1e-15);
  EXPECT_NEAR(a[0].mean_bias_err, 0.02 / std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(a[0].mean_of_realisations, (0.02 + 0.06 + 0.10 + 18.0) / 4, 1e-12);
  // The paper's mean: inverse bootstrap variance weights 1e4, 1111.1, 400.
  const double w1 = 1e4, w2 = 1 / 9e-4, w3 = 400;
  EXPECT_NEAR(a[0].weighted_mean_bias, (w1 * 0.01 + w2 * 0.03 + w3 * 0.05) / (w1 + w2 + w3), 1e-14);
  EXPECT_NEAR(a[0].weighted_mean_bias_err, 1 / std::sqrt(w1 + w2 + w3), 1e-14);
}

TEST(ClusterValidationUnits, ShardsPartitionTheUnits) {
  ClusterValidationConfig c = tiny_config();
  c.haloes = {{1e15, 3.95}, {5e14, 3.88}};
  c.realisations = 5;
  const auto all = cluster_units(c);
  EXPECT_EQ(all.size(), 20u);
  std::size_t n = 0;
  for (int i = 0; i < 4; ++i) {
    const auto part = cluster_units(c, i, 4);
    n += part.size();
    ASSERT_EQ(part.size() % 2, 0u);
    for (std::size_t k = 0; k < part.size(); k += 2) {  // both modes of a realisation go together
      EXPECT_EQ(part[k].halo, part[k + 1].halo);
      EXPECT_EQ(part[k].realisation, part[k + 1].realisation);
    }
  }
  EXPECT_EQ(n, all.size());
  EXPECT_THROW(cluster_units(c, 4, 4), core::Error);
}

TEST(ClusterValidationUnits, SeedsFollowTheMassNotItsPosition) {
  EXPECT_EQ(realisation_seed(3, 1e15, 2), realisation_seed(3, 1e15 * (1 + 1e-12), 2));
  EXPECT_NE(realisation_seed(3, 1e15, 2), realisation_seed(3, 1e15, 3));
  EXPECT_NE(realisation_seed(3, 1e15, 2), realisation_seed(3, 1.1e15, 2));
  EXPECT_NE(realisation_seed(3, 1e15, 2), realisation_seed(4, 1e15, 2));
}

TEST(ClusterValidationUnits, BadConfigurationsAreRejected) {
  ClusterValidationConfig c = tiny_config();
  c.realisations = 0;
  EXPECT_THROW(validate_config(c), core::Error);
  c = tiny_config();
  c.bin_edges_arcsec = {10, 5};
  EXPECT_THROW(validate_config(c), core::Error);
  EXPECT_THROW(cluster_lens_mode_from_string("xlens"), core::Error);
}

}  // namespace
}  // namespace anacal::validation

namespace anacal::validation {
namespace {

// The smooth response model R(θ) = a + b ln θ: recovered exactly from responses on that line,
// weighted by the counts (a bin of many sources pulls the line more than a bin of few), and not
// usable from one radius or no sources.
TEST(SmoothResponse, FitsTheLineWeightedByCountsAndNeedsTwoRadii) {
  const std::vector<double> theta = {40, 80, 160, 320};
  std::vector<double> r;
  for (double t : theta) r.push_back(0.30 - 0.02 * std::log(t));
  const SmoothResponse line = fit_smooth_response(theta, r, {10, 20, 40, 80});
  ASSERT_TRUE(line.usable);
  EXPECT_NEAR(line.a, 0.30, 1e-12);
  EXPECT_NEAR(line.b, -0.02, 1e-12);
  EXPECT_NEAR(line.at(100), 0.30 - 0.02 * std::log(100.0), 1e-12);

  // One outlying bin: the fitted value there moves towards it more when it holds more sources.
  std::vector<double> off = r;
  off[0] += 0.05;
  const double few = fit_smooth_response(theta, off, {1, 20, 40, 80}).at(40);
  const double many = fit_smooth_response(theta, off, {1000, 20, 40, 80}).at(40);
  EXPECT_GT(many - r[0], few - r[0]);
  EXPECT_GT(few, r[0]);

  EXPECT_FALSE(fit_smooth_response({50, 50}, {0.2, 0.3}, {5, 5}).usable);
  EXPECT_FALSE(fit_smooth_response(theta, r, {0, 0, 7, 0}).usable);
  EXPECT_FALSE(fit_smooth_response({}, {}, {}).usable);
  EXPECT_TRUE(std::isnan(SmoothResponse{}.at(100)));
}

// The response line pooled over haloes: exact on responses that lie on a line; its jackknife
// unit is the realisation index (realisation k of every halo together), so three haloes sharing
// six indices give six units, not eighteen; the errors follow the spread of the units and vanish
// with it; fewer than three units give no error; one populated bin gives no line.
TEST(PooledResponse, FitsOneLineOverHaloesAndJackknifesOverRealisationIndices) {
  const std::vector<double> edges = {0, 0.1, 0.2, 0.4};
  const double a = 0.24, s = 0.06;
  auto halo = [&](int realisations, double scatter) {
    std::map<int, ResponseHistogram> out;
    for (int id = 0; id < realisations; ++id) {
      ResponseHistogram h(edges);
      for (std::size_t b = 0; b + 1 < edges.size(); ++b) {
        const double x = 0.5 * (edges[b] + edges[b + 1]);
        // Two entries per bin, symmetric about a value that moves from realisation to realisation.
        const double shift = scatter * ((id % 3) - 1.0) * (b + 1.0);
        for (double d : {-0.01, 0.01}) h.add(x, a + s * x + shift + d);
      }
      out.emplace(id, h);
    }
    return out;
  };
  const PooledResponseModel exact = fit_pooled_response({halo(6, 0), halo(6, 0), halo(4, 0)});
  ASSERT_TRUE(exact.usable);
  EXPECT_EQ(exact.haloes, 3);
  EXPECT_EQ(exact.units, 6);
  EXPECT_EQ(exact.dof, 1);
  EXPECT_NEAR(exact.intercept, a, 1e-12);
  EXPECT_NEAR(exact.slope, s, 1e-12);
  EXPECT_NEAR(exact.slope_err, 0, 1e-12);
  EXPECT_NEAR(exact.ratio(0.3, 0.01), (a + 0.3 * s) / (a + 0.01 * s), 1e-12);
  EXPECT_NEAR(exact.ratio_err(0.3, 0.01), 0, 1e-12);

  const PooledResponseModel noisy = fit_pooled_response({halo(6, 0.002), halo(6, 0.002), halo(4, 0.002)});
  ASSERT_TRUE(noisy.usable);
  EXPECT_GT(noisy.slope_err, 1e-4);
  EXPECT_GT(noisy.ratio_err(0.3, 0.01), 1e-4);
  const PooledResponseModel noisier = fit_pooled_response({halo(6, 0.004), halo(6, 0.004), halo(4, 0.004)});
  EXPECT_GT(noisier.slope_err, 1.8 * noisy.slope_err);  // twice the spread between units (the weights move a little)

  const PooledResponseModel two_units = fit_pooled_response({halo(2, 0.002)});
  EXPECT_TRUE(two_units.usable);
  EXPECT_TRUE(std::isnan(two_units.slope_err));
  EXPECT_TRUE(std::isnan(two_units.ratio_err(0.3, 0.01)));

  std::map<int, ResponseHistogram> one_bin;
  for (int id = 0; id < 4; ++id) {
    ResponseHistogram h(edges);
    h.add(0.05, 0.2);
    h.add(0.05, 0.3);
    one_bin.emplace(id, h);
  }
  EXPECT_FALSE(fit_pooled_response({one_bin}).usable);
  EXPECT_FALSE(fit_pooled_response({}).usable);
}

}  // namespace
}  // namespace anacal::validation

namespace anacal::validation {
namespace {

// The opt-in speed options of issue 16 (render_fft, noise_generator) must not move the stored
// results of the default configuration (the headline campaign's files are checked by their
// fingerprint): they enter it only when set. Set, a unit runs (the Box-Muller renoising noise is
// made by the validation itself) and gives other numbers from the same galaxies.
TEST(ClusterValidationSpeedOptions, EnterTheFingerprintOnlyWhenSet) {
  const ClusterValidationConfig base;
  EXPECT_EQ(cluster_fingerprint(base), "2ac0e9fff3aa1b94966e6e020aeedb7dd17215d99f57f34d075898d97c650033");
  ClusterValidationConfig compact = base, boxmuller = base;
  compact.render_fft = render::FftRule::kCompact;
  boxmuller.noise_generator = sim::NoiseGenerator::kBoxMuller;
  EXPECT_NE(cluster_fingerprint(compact), cluster_fingerprint(base));
  EXPECT_NE(cluster_fingerprint(boxmuller), cluster_fingerprint(base));
  EXPECT_NE(cluster_fingerprint(compact), cluster_fingerprint(boxmuller));

  ClusterValidationConfig tiny = tiny_config();
  tiny.size = 240;
  ClusterValidationConfig fast = tiny;
  fast.render_fft = render::FftRule::kCompact;
  fast.noise_generator = sim::NoiseGenerator::kBoxMuller;
  const ClusterRealisationResult a = run_cluster_unit(tiny, {}, 2), b = run_cluster_unit(fast, {}, 2);
  EXPECT_NE(a.fingerprint, b.fingerprint);
  ASSERT_EQ(a.members.size(), b.members.size());
  for (std::size_t m = 0; m < a.members.size(); ++m) {
    EXPECT_EQ(a.members[m].sources, b.members[m].sources);  // the same galaxies
    EXPECT_GT(b.members[m].detections, 0);
    EXPECT_FALSE(a.members[m] == b.members[m]);             // other noise
  }
}

}  // namespace
}  // namespace anacal::validation
