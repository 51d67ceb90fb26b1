// The constant-shear test on tiny configurations: noiseless m ~ 0, determinism, stored results and
// resume, bad options.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "anacal/core/error.h"
#include "anacal/validation/constant_shear.h"
#include "temp_dir.h"
#include "error_code.h"

namespace anacal::validation {
namespace {

namespace fs = std::filesystem;

ConstantShearConfig tiny_isolated() {
  ConstantShearConfig c;
  c.gammas = {0.02};
  c.kappas = {0.0};
  c.populations = {Population::kIsolated};
  c.groups = 3;
  c.isolated_cells = 4;  // 4 galaxies x 4 rotations per group
  c.isolated_mag_max = 24.0;
  c.seed = 7;
  return c;
}

using anacal::testing::TempDir;  // tests/support/temp_dir.h

RunOptions with_threads(int threads) {
  RunOptions r;
  r.threads = threads;
  return r;
}

using anacal::testing::code_of;  // tests/support/error_code.h

TEST(ConstantShear, NoiselessIsolatedForcedHasNoBias) {
  ConstantShearConfig c = tiny_isolated();
  c.noise_sigma = 0;
  c.gammas = {0.02, 0.08};
  const ConstantShearSummary s = run_constant_shear(c, with_threads(1));
  ASSERT_EQ(s.entries.size(), 2u);
  for (const EntryResult& e : s.entries) {
    SCOPED_TRACE("gamma " + std::to_string(e.key.gamma));
    EXPECT_EQ(e.galaxies, 3 * 16);
    EXPECT_EQ(e.forced.rows_plus, 48);
    EXPECT_GT(e.forced.w_positive_plus, 20);
    // Noiseless, forced at the true centres, 4 rotations: only the O(g^2) response term remains.
    EXPECT_LT(std::fabs(e.forced.value.m), e.key.gamma < 0.05 ? 1.5e-3 : 1e-2);
    EXPECT_LT(std::fabs(e.forced.value.c), 2e-4);
    EXPECT_LT(std::fabs(e.forced.value.c2), 2e-4);
    // Detection finds the weighted galaxies (its m is not tested here: a few double detections
    // with |dw/dg| in the hundreds dominate so small a sample, docs/design/fpfs.md pitfall 6).
    EXPECT_GE(e.detect.w_positive_plus, e.forced.w_positive_plus * 9 / 10);
  }
  ASSERT_FALSE(s.fits.empty());
  EXPECT_EQ(s.fits.front().points, 2);
  EXPECT_TRUE(std::isfinite(s.fits.front().a_err));
}

TEST(ConstantShear, NoiselessAnacalGridForcedHasNoBias) {
  ConstantShearConfig c = tiny_isolated();
  c.noise_sigma = 0;
  c.isolated_anacal_grid = true;
  const ConstantShearSummary s = run_constant_shear(c, with_threads(2));
  const EntryResult& e = s.entries.at(0);
  EXPECT_LT(std::fabs(e.forced.value.m), 1.5e-3);
  EXPECT_LT(std::fabs(e.forced.value.c), 2e-4);
  EXPECT_GT(e.forced.w_positive_plus, 30);  // bright and large: most are weighted
}

TEST(ConstantShear, GroupsAreDeterministicAndThreadIndependent) {
  const ConstantShearConfig c = tiny_isolated();
  const GroupRunner runner(c);
  const auto keys = entries_of(c);
  const GroupResult a = runner.run(1, keys, 1), b = runner.run(1, keys, 2), other = runner.run(2, keys, 1);
  ASSERT_EQ(a.entries.size(), 1u);
  EXPECT_EQ(a.entries, b.entries);
  EXPECT_NE(a.entries, other.entries);
  EXPECT_EQ(a.fingerprint, fingerprint(c));
}

TEST(ConstantShear, GroupFileRoundTripsExactly) {
  const ConstantShearConfig c = tiny_isolated();
  const GroupRunner runner(c);
  const GroupResult r = runner.run(0, entries_of(c), 1);
  const GroupResult back = parse_group(format_group(r), "memory");
  EXPECT_EQ(back.entries, r.entries);
  EXPECT_EQ(back.group, r.group);
  EXPECT_EQ(back.fingerprint, r.fingerprint);
  EXPECT_EQ(back.seconds, r.seconds);
  std::string text = format_group(r);
  EXPECT_EQ(code_of([&] { parse_group(text.substr(0, text.size() / 2), "half.txt"); }), core::ErrorCode::kDataLoss);
  EXPECT_EQ(code_of([&] { parse_group("hello\n", "junk.txt"); }), core::ErrorCode::kDataLoss);
  text[text.find("forced ") + 7] = 'x';
  EXPECT_EQ(code_of([&] { parse_group(text, "bad.txt"); }), core::ErrorCode::kDataLoss);
}

TEST(ConstantShear, ResumeFromStoredResultsGivesIdenticalNumbers) {
  TempDir dir;
  ConstantShearConfig c = tiny_isolated();
  RunOptions ro;
  ro.threads = 2;
  ro.results_dir = dir.path().string();
  const ConstantShearSummary first = run_constant_shear(c, ro);
  EXPECT_EQ(first.groups_computed, 3);
  for (int g = 0; g < 3; ++g) EXPECT_TRUE(fs::exists(dir.path() / group_file_name(g)));

  const ConstantShearSummary again = run_constant_shear(c, ro);
  EXPECT_EQ(again.groups_resumed, 3);
  EXPECT_EQ(again.groups_computed, 0);
  // An interrupted run: one group lost, recomputed on resume.
  fs::remove(dir.path() / group_file_name(1));
  const ConstantShearSummary resumed = run_constant_shear(c, ro);
  EXPECT_EQ(resumed.groups_computed, 1);
  for (const ConstantShearSummary* s : {&again, &resumed}) {
    ASSERT_EQ(s->entries.size(), first.entries.size());
    EXPECT_EQ(s->entries[0].forced.value.m, first.entries[0].forced.value.m);
    EXPECT_EQ(s->entries[0].forced.m_err, first.entries[0].forced.m_err);
    EXPECT_EQ(s->entries[0].detect.value.m, first.entries[0].detect.value.m);
    EXPECT_EQ(s->entries[0].forced.value.c, first.entries[0].forced.value.c);
  }
  // More groups reuse the stored ones; a new entry is added to the stored groups.
  c.groups = 4;
  c.kappas = {0.0, 0.05};
  const ConstantShearSummary extended = run_constant_shear(c, ro);
  EXPECT_EQ(extended.groups_computed, 4);  // each group lacked the kappa 0.05 entry
  EXPECT_EQ(extended.entries.size(), 2u);
  const auto stored = read_group_file(ro.results_dir, 0);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->entries.size(), 2u);
  // Results of another configuration are refused, naming the file.
  c.seed = 8;
  try {
    run_constant_shear(c, ro);
    ADD_FAILURE() << "expected a fingerprint mismatch";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kFailedPrecondition);
    EXPECT_NE(std::string(e.what()).find("group-000000.txt"), std::string::npos);
  }
}

TEST(ConstantShear, SummaryIsIndependentOfGroupOrder) {
  const ConstantShearConfig c = tiny_isolated();
  const GroupRunner runner(c);
  std::vector<GroupResult> groups;
  for (int g = 0; g < 3; ++g) groups.push_back(runner.run(g, entries_of(c), 1));
  const ConstantShearSummary a = summarise(c, groups);
  std::swap(groups[0], groups[2]);
  const ConstantShearSummary b = summarise(c, groups);
  EXPECT_EQ(a.entries[0].forced.value.m, b.entries[0].forced.value.m);
  EXPECT_EQ(a.entries[0].forced.m_err, b.entries[0].forced.m_err);
  EXPECT_EQ(a.entries[0].detect.c_err, b.entries[0].detect.c_err);
  groups.push_back(groups[0]);
  EXPECT_EQ(code_of([&] { summarise(c, groups); }), core::ErrorCode::kInvalidArgument);  // a group twice
}

TEST(ConstantShear, BlendedTinyFieldRuns) {
  ConstantShearConfig c;
  c.gammas = {0.02};
  c.kappas = {0.05};
  c.populations = {Population::kBlended};
  c.groups = 2;
  c.blended_size = 256;
  c.noise_sigma = 0;
  const ConstantShearSummary s = run_constant_shear(c, with_threads(2));
  ASSERT_EQ(s.entries.size(), 1u);
  const EntryResult& e = s.entries[0];
  EXPECT_NEAR(e.g_true, 0.02 / 0.95, 1e-15);
  EXPECT_GT(e.galaxies, 4 * 50);  // 238 per arcmin^2 over ~1 arcmin^2, 4 rotations
  EXPECT_EQ(e.forced.rows_plus, e.galaxies);
  EXPECT_GT(e.detect.rows_plus, 0);
  EXPECT_TRUE(std::isfinite(e.forced.value.m));
  EXPECT_LT(std::fabs(e.forced.value.m), 0.05);  // blended, noiseless: loose
}

TEST(ConstantShear, RejectsBadOptions) {
  auto bad = [](auto edit) {
    ConstantShearConfig c = tiny_isolated();
    edit(c);
    return code_of([&] { validate(c); });
  };
  EXPECT_EQ(bad([](ConstantShearConfig&) {}), core::ErrorCode::kOk);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.gammas.clear(); }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.gammas = {0.02, 0.02}; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.gammas = {0.0}; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.gammas = {0.6}; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.kappas = {-0.1}; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.groups = 0; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.isolated_cells = 5; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.cell_pixels = 32; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.noise_sigma = -1; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.populations.clear(); }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](ConstantShearConfig& c) { c.blended_size = 100; }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([] { population_from_string("crowded"); }), core::ErrorCode::kInvalidArgument);
  ConstantShearConfig one = tiny_isolated();
  one.groups = 1;
  EXPECT_EQ(code_of([&] { run_constant_shear(one, {}); }), core::ErrorCode::kInvalidArgument);
  // The fingerprint ignores the entry lists and the group count, not the seed.
  ConstantShearConfig a = tiny_isolated(), b = tiny_isolated();
  b.groups = 9;
  b.gammas = {0.02, 0.14};
  EXPECT_EQ(fingerprint(a), fingerprint(b));
  b.seed = 99;
  EXPECT_NE(fingerprint(a), fingerprint(b));
}


// Position-fixed blended pairs (BlendedPositions::kFixed) must put every source at the same pixel
// in the +g and -g images, so that the shared noise and the neighbours sit at the same place
// relative to it; only the shapes carry +-g. The default (kSheared) moves the sources with the
// lensed scene. The runner draws its blended images from exactly these placements.
TEST(ConstantShear, FixedBlendedPositionsAreTheSameInBothImages) {
  ConstantShearConfig c;
  c.populations = {Population::kBlended};
  const EntryKey e{Population::kBlended, 0.02, 0.05};
  const std::vector<double> bx = {0, 400, -300, 10, 455}, by = {0, -350, 200, 1, 0};  // the last is outside
  c.blended_positions = BlendedPositions::kFixed;
  const BlendedPlacement fixed = place_blended(c, e, bx, by);
  c.blended_positions = BlendedPositions::kSheared;
  const BlendedPlacement sheared = place_blended(c, e, bx, by);
  ASSERT_EQ(fixed.kept, (std::vector<std::size_t>{0, 1, 2, 3}));
  EXPECT_EQ(sheared.kept, fixed.kept);  // the same galaxies in both designs
  for (std::size_t q = 0; q < fixed.kept.size(); ++q) {
    EXPECT_EQ(fixed.x[0][q], fixed.x[1][q]) << q;
    EXPECT_EQ(fixed.y[0][q], fixed.y[1][q]) << q;
    // The fixed position is the mean of the scene-sheared pair's, and the shapes still get +-g.
    EXPECT_NEAR(fixed.x[0][q], (sheared.x[0][q] + sheared.x[1][q]) / 2, 1e-9) << q;
    EXPECT_NEAR(fixed.y[0][q], (sheared.y[0][q] + sheared.y[1][q]) / 2, 1e-9) << q;
    EXPECT_GT(fixed.lensed[0][q].g1, 0);
    EXPECT_EQ(fixed.lensed[1][q].g1, -fixed.lensed[0][q].g1);
    EXPECT_EQ(fixed.lensed[0][q].mu, fixed.lensed[1][q].mu);
    EXPECT_EQ(fixed.lensed[0][q].g1, sheared.lensed[0][q].g1);
  }
  // Scene-sheared: a source 400 px out moves by 2 g sqrt(mu/(1-g^2)) 400 ~ 18 px between the images.
  EXPECT_GT(std::fabs(sheared.x[0][1] - sheared.x[1][1]), 10.0);
  EXPECT_EQ(sheared.x[0][0], sheared.x[1][0]);  // the centre stays
  EXPECT_EQ(code_of([&] { place_blended(c, e, bx, std::vector<double>{0}); }), core::ErrorCode::kInvalidArgument);
}

// A tiny blended run in both designs: the same galaxies (equal counts), different numbers.
TEST(ConstantShear, FixedAndShearedBlendedRunsDiffer) {
  ConstantShearConfig c;
  c.gammas = {0.02};
  c.kappas = {0.0};
  c.populations = {Population::kBlended};
  c.blended_size = 256;
  c.noise_sigma = 0;
  const GroupRunner sheared_runner(c);
  c.blended_positions = BlendedPositions::kFixed;
  const GroupRunner fixed_runner(c);
  const std::vector<EntryKey> keys = entries_of(c);
  const GroupResult a = sheared_runner.run(0, keys), b = fixed_runner.run(0, keys);
  ASSERT_EQ(a.entries.size(), 1u);
  ASSERT_EQ(b.entries.size(), 1u);
  EXPECT_EQ(a.entries[0].galaxies, b.entries[0].galaxies);
  EXPECT_NE(a.entries[0].forced, b.entries[0].forced);
  EXPECT_NE(a.fingerprint, b.fingerprint);
}

// Results stored before the later options existed must keep resuming: the default configuration
// keeps its fingerprint (computed before BlendedPositions, unit_weight and threshold_noise_sigma
// were added), and each option changes it when set.
TEST(ConstantShear, LaterOptionsChangeTheFingerprintOnlyWhenSet) {
  const ConstantShearConfig base = tiny_isolated();
  EXPECT_EQ(fingerprint(base), "6ef2d077e1d8bfa3f618bf0ff26dd3a1bdfbddd7adc8d5c2affb276c0eacd5e5");
  ConstantShearConfig fixed = base, unit = base, threshold = base;
  fixed.blended_positions = BlendedPositions::kFixed;
  unit.unit_weight = true;
  threshold.threshold_noise_sigma = 0.3;
  EXPECT_NE(fingerprint(fixed), fingerprint(base));
  EXPECT_NE(fingerprint(unit), fingerprint(base));
  EXPECT_NE(fingerprint(threshold), fingerprint(base));
  EXPECT_NE(fingerprint(unit), fingerprint(threshold));
  EXPECT_EQ(blended_positions_from_string("fixed"), BlendedPositions::kFixed);
  EXPECT_EQ(to_string(BlendedPositions::kSheared), "sheared");
  EXPECT_EQ(code_of([] { blended_positions_from_string("moved"); }), core::ErrorCode::kInvalidArgument);
  threshold.threshold_noise_sigma = -1;
  EXPECT_EQ(code_of([&] { validate(threshold); }), core::ErrorCode::kInvalidArgument);
}

// w = 1 ablation: every forced row carries weight (none dropped by the selection), the numbers
// differ from the weighted estimator's, and noiseless the shear is still recovered.
TEST(ConstantShear, UnitWeightCountsEveryMeasuredRow) {
  ConstantShearConfig c = tiny_isolated();
  c.noise_sigma = 0;
  c.isolated_mag_max = 25.5;  // faint galaxies too, some of which the weight drops
  c.isolated_cells = 8;
  const std::vector<EntryKey> keys = entries_of(c);
  const GroupResult weighted = GroupRunner(c).run(0, keys);
  c.unit_weight = true;
  const GroupResult unit = GroupRunner(c).run(0, keys);
  const PairSums& w = weighted.entries[0].forced;
  const PairSums& u = unit.entries[0].forced;
  EXPECT_EQ(u.w_positive[0], u.rows[0]);
  EXPECT_EQ(u.w_positive[1], u.rows[1]);
  EXPECT_LT(w.w_positive[0], w.rows[0]);
  EXPECT_NE(u, w);
  EXPECT_LT(std::fabs(bias_from_sums(u, keys[0].g_true()).m), 5e-3);
}

// The noise scan's premise: --noise-sigma changes only the noise amplitude, not the galaxies, and
// threshold_noise_sigma sets the selection the estimator uses. Noiseless images measured with the
// thresholds of sigma = LSST (the noiseless default) give the same sums as with the default; a
// vanishing noise with the same thresholds gives nearly the same numbers (same galaxies).
TEST(ConstantShear, NoiseSigmaKeepsTheGalaxiesAndThresholdSigmaSetsTheSelection) {
  ConstantShearConfig c = tiny_isolated();
  c.noise_sigma = 0;
  const std::vector<EntryKey> keys = entries_of(c);
  const GroupResult noiseless = GroupRunner(c).run(0, keys);
  c.threshold_noise_sigma = sim::kLsstIBandNoiseSigma;
  EXPECT_EQ(GroupRunner(c).run(0, keys).entries, noiseless.entries);
  c.noise_sigma = 1e-9;
  const GroupResult faint_noise = GroupRunner(c).run(0, keys);
  EXPECT_EQ(faint_noise.entries[0].forced.rows, noiseless.entries[0].forced.rows);
  EXPECT_EQ(faint_noise.entries[0].forced.w_positive, noiseless.entries[0].forced.w_positive);
  const double g = keys[0].g_true();
  EXPECT_NEAR(bias_from_sums(faint_noise.entries[0].forced, g).m, bias_from_sums(noiseless.entries[0].forced, g).m, 1e-5);
  c.noise_sigma = 0;
  c.threshold_noise_sigma = 5;  // a far higher M00 cut: the selection changes
  EXPECT_NE(GroupRunner(c).run(0, keys).entries, noiseless.entries);
}

}  // namespace
}  // namespace anacal::validation

namespace anacal::validation {
namespace {

// Issue 16's opt-in speed options: in the fingerprint only when set (the default keeps the one
// pinned above), and carried into the runs.
TEST(ConstantShearSpeedOptions, EnterTheFingerprintOnlyWhenSet) {
  const ConstantShearConfig base;
  ConstantShearConfig compact = base, boxmuller = base;
  compact.render_fft = render::FftRule::kCompact;
  boxmuller.noise_generator = sim::NoiseGenerator::kBoxMuller;
  EXPECT_NE(fingerprint(compact), fingerprint(base));
  EXPECT_NE(fingerprint(boxmuller), fingerprint(base));
  EXPECT_NE(fingerprint(compact), fingerprint(boxmuller));

  ConstantShearConfig tiny = tiny_isolated(), fast = tiny_isolated();
  fast.render_fft = render::FftRule::kCompact;
  fast.noise_generator = sim::NoiseGenerator::kBoxMuller;
  const std::vector<EntryKey> keys = entries_of(tiny);
  const GroupResult a = GroupRunner(tiny).run(0, keys), b = GroupRunner(fast).run(0, keys);
  ASSERT_EQ(a.entries.size(), 1u);
  ASSERT_EQ(b.entries.size(), 1u);
  EXPECT_EQ(a.entries[0].galaxies, b.entries[0].galaxies);  // the same galaxies
  EXPECT_NE(a.entries[0].forced, b.entries[0].forced);      // other noise
  EXPECT_EQ(b.fingerprint, fingerprint(fast));
}

}  // namespace
}  // namespace anacal::validation
