// Process-level properties: 90-degree rotation, forced positions, thread-count independence,
// seeded renoising, cancellation, extra kernels, presets and the catalogue table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstring>
#include <stop_token>

#include "anacal/config/settings.h"
#include "anacal/core/error.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/fpfs/noise_image.h"
#include "fpfs_test_util.h"

namespace anacal::fpfs {
namespace {

using testing::read_reference_image;

// Every value bit for bit (the doubles, then the flag; not the struct's padding after it).
bool same_bits(const std::vector<FpfsRow>& a, const std::vector<FpfsRow>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (std::memcmp(&a[k], &b[k], offsetof(FpfsRow, flag)) != 0 || a[k].flag != b[k].flag) return false;
  return true;
}

class ReferenceImage : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    image_ = new core::ImageD(read_reference_image("isolated_exp/image.fits"));
    noise_ = new core::ImageD(read_reference_image("isolated_exp/noise.fits"));
    psf_ = new core::ImageD(read_reference_image("isolated_exp/psf.fits"));
  }
  static void TearDownTestSuite() {
    delete image_;
    delete noise_;
    delete psf_;
  }
  static core::ImageD* image_;
  static core::ImageD* noise_;
  static core::ImageD* psf_;
};
core::ImageD* ReferenceImage::image_ = nullptr;
core::ImageD* ReferenceImage::noise_ = nullptr;
core::ImageD* ReferenceImage::psf_ = nullptr;

TEST(Rotation, NinetyDegreesFlipsEllipticities) {
  // Noiseless elliptical Gaussian on a 129 x 129 image, rotated about the centre pixel (64, 64)
  // with a 90-degree-symmetric PSF: (e1, e2) -> (-e1, -e2), M00, M20 and w unchanged.
  EstimatorOptions opt;
  opt.psf = testing::gaussian_psf(64, 1.5);
  opt.pixel_scale = 0.2;
  opt.noise_variance = 0.01;
  const Estimator est(opt);
  core::ImageD image(129, 129);
  testing::add_gaussian(image, 64, 64, 9.0, 4.0, 1.7, 500);
  core::ImageD rotated(129, 129);
  for (int y = -64; y <= 64; ++y)
    for (int x = -64; x <= 64; ++x) rotated(64 + y, 64 + x) = image(64 - x, 64 + y);  // (x, y) -> (-y, x)
  const std::vector<Position> centre = {{64, 64}};
  const FpfsRow a = est.process(image, Renoising::none(), &centre).rows.at(0);
  const FpfsRow b = est.process(rotated, Renoising::none(), &centre).rows.at(0);
  ASSERT_GT(std::abs(a.e1), 0.02);
  ASSERT_GT(std::abs(a.e2), 0.02);
  EXPECT_NEAR(b.e1, -a.e1, 1e-12);
  EXPECT_NEAR(b.e2, -a.e2, 1e-12);
  EXPECT_NEAR(b.q1, -a.q1, 1e-12);
  EXPECT_NEAR(b.q2, -a.q2, 1e-12);
  EXPECT_NEAR(b.m00, a.m00, 1e-12 * a.m00);
  EXPECT_NEAR(b.m20, a.m20, 1e-12 * std::abs(a.m20));
  EXPECT_NEAR(b.de1_dg1, a.de1_dg1, 1e-12);
  EXPECT_NEAR(b.w, a.w, 1e-12);
}

// Every stage reports its items and ends complete; reporting changes no result.
TEST_F(ReferenceImage, ProgressCountsEveryPatchAndBatch) {
  const Estimator est(testing::reference_options(*psf_));
  core::Progress progress;
  ProcessOptions po;
  po.threads = 2;
  po.progress = &progress;
  const Result with = est.process(*image_, Renoising::seed(7), nullptr, po);
  const core::Progress::Snapshot last = progress.snapshot();
  EXPECT_EQ(last.stages_begun, 3);  // noise generation, detection, measurement
  EXPECT_EQ(last.stage, "measurement");
  EXPECT_EQ(last.done, last.total);
  EXPECT_EQ(last.total, static_cast<std::int64_t>((with.rows.size() + 31) / 32));
  po.progress = nullptr;
  EXPECT_TRUE(same_bits(with.rows, est.process(*image_, Renoising::seed(7), nullptr, po).rows));
}

TEST_F(ReferenceImage, ForcedPositionsReproduceTheDetectionRun) {
  const Estimator est(testing::reference_options(*psf_));
  const Result detected = est.process(*image_, Renoising::image(*noise_));
  ASSERT_GT(detected.rows.size(), 200u);
  std::vector<Position> positions;
  for (const FpfsRow& r : detected.rows) positions.push_back({r.y, r.x});
  const Result forced = est.process(*image_, Renoising::image(*noise_), &positions);
  EXPECT_TRUE(forced.summary.forced);
  EXPECT_EQ(forced.summary.patches, 0);
  EXPECT_TRUE(same_bits(forced.rows, detected.rows));
  // detect() + measure() are the same two stages.
  const std::vector<Position> found = est.detect(*image_, noise_);
  EXPECT_EQ(found, positions);
  EXPECT_TRUE(same_bits(est.measure(*image_, noise_, found).rows, detected.rows));
}

TEST_F(ReferenceImage, ResultsDoNotDependOnTheThreadCount) {
  const Estimator est(testing::reference_options(*psf_));
  std::vector<Result> results;
  for (int threads : {1, 2, 3}) {
    ProcessOptions po;
    po.threads = threads;
    results.push_back(est.process(*image_, Renoising::image(*noise_), nullptr, po));
    EXPECT_EQ(results.back().summary.threads, threads);
  }
  EXPECT_TRUE(same_bits(results[0].rows, results[1].rows));
  EXPECT_TRUE(same_bits(results[0].rows, results[2].rows));
  // Also with a generated noise image and forced sub-pixel positions.
  std::vector<Position> positions;
  for (std::size_t k = 0; k < results[0].rows.size(); ++k)
    positions.push_back({results[0].rows[k].y + 0.1 * (k % 5) - 0.2, results[0].rows[k].x - 0.07 * (k % 7)});
  ProcessOptions one, three;
  one.threads = 1;
  three.threads = 3;
  EXPECT_TRUE(same_bits(est.process(*image_, Renoising::seed(5), &positions, one).rows,
                        est.process(*image_, Renoising::seed(5), &positions, three).rows));
}

TEST_F(ReferenceImage, SeededRenoisingIsDeterministicAndSeedDependent) {
  const Estimator est(testing::reference_options(*psf_));
  const Result a = est.process(*image_, Renoising::seed(42));
  const Result b = est.process(*image_, Renoising::seed(42));
  const Result c = est.process(*image_, Renoising::seed(43));
  EXPECT_EQ(a.summary.renoising, Renoising::Kind::kSeed);
  EXPECT_EQ(a.summary.seed, 42u);
  EXPECT_TRUE(same_bits(a.rows, b.rows));
  EXPECT_FALSE(same_bits(a.rows, c.rows));
  // Same as passing the generated image explicitly.
  const core::ImageD noise = generate_noise_image(image_->ny(), image_->nx(), 0.3549, 42);
  EXPECT_TRUE(same_bits(a.rows, est.process(*image_, Renoising::image(noise)).rows));
  // Roughly the same galaxies as with AnaCal's noise image.
  EXPECT_NEAR(static_cast<double>(a.rows.size()), 232.0, 25.0);
}

TEST_F(ReferenceImage, StopTokenCancels) {
  const Estimator est(testing::reference_options(*psf_));
  std::stop_source stop;
  stop.request_stop();
  ProcessOptions po;
  po.stop = stop.get_token();
  for (int threads : {1, 2}) {
    po.threads = threads;
    try {
      est.process(*image_, Renoising::image(*noise_), nullptr, po);
      ADD_FAILURE() << "no cancellation";
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kCancelled);
    }
    try {
      est.detect(*image_, nullptr, po);
      ADD_FAILURE() << "no cancellation";
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kCancelled);
    }
    const std::vector<Position> one = {{500, 500}};
    try {
      est.measure(*image_, nullptr, one, po);
      ADD_FAILURE() << "no cancellation";
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kCancelled);
    }
  }
}

TEST_F(ReferenceImage, ExtraKernelsUseTheirOwnKmax) {
  EstimatorOptions opt = testing::reference_options(*psf_);
  opt.fpfs.sigma_shapelets1 = 0.45;
  opt.fpfs.sigma_shapelets2 = 0.52;  // the base kernel again: its columns must repeat the base ones
  const Estimator est(opt);
  ASSERT_EQ(est.summary().extra_kernels.size(), 2u);
  EXPECT_EQ(est.summary().extra_kernels[0].kmax.steps, 30);
  EXPECT_EQ(est.summary().extra_kernels[1].kmax.steps, 25);
  const Result r = est.process(*image_, Renoising::image(*noise_));
  ASSERT_EQ(r.extra.size(), 2u);
  EXPECT_EQ(r.extra[0].prefix, "fpfs1_");
  EXPECT_EQ(r.extra[1].prefix, "fpfs2_");
  ASSERT_EQ(r.extra[1].shapes.size(), r.rows.size());
  for (std::size_t k = 0; k < r.rows.size(); ++k) {
    const FpfsShape& s = r.extra[1].shapes[k];
    EXPECT_EQ(s.e1, r.rows[k].e1);
    EXPECT_EQ(s.de2_dg2, r.rows[k].de2_dg2);
    EXPECT_EQ(s.dq1_dg1, r.rows[k].dq1_dg1);
    EXPECT_EQ(s.m20, r.rows[k].m20);
    EXPECT_NE(r.extra[0].shapes[k].m00, r.rows[k].m00);
  }
  // The base catalogue is unchanged by the extra kernels.
  const Estimator base(testing::reference_options(*psf_));
  EXPECT_TRUE(same_bits(r.rows, base.process(*image_, Renoising::image(*noise_)).rows));
  const io::Table t = make_table(r.rows, r.extra);
  EXPECT_EQ(t.columns().size(), 22u + 2 * 18u);  // 21 row columns + fpfs_flag
  EXPECT_NE(t.find("fpfs1_dm22s_dg2"), nullptr);
  EXPECT_EQ(t.at("fpfs2_m00").unit, "arcsec-2");
  // Only the second extra kernel: still named fpfs2_.
  opt.fpfs.sigma_shapelets1 = -1;
  const Estimator second(opt);
  const std::vector<Position> one = {{r.rows[0].y, r.rows[0].x}};
  EXPECT_EQ(second.process(*image_, Renoising::none(), &one).extra.at(0).prefix, "fpfs2_");
}

TEST_F(ReferenceImage, UpperFluxCutCanBeSwitchedOff) {
  EstimatorOptions opt = testing::reference_options(*psf_);
  const Estimator with_cut(opt);
  opt.fpfs.m00_max.reset();
  const Estimator without(opt);
  const Result a = with_cut.process(*image_, Renoising::image(*noise_));
  const Result b = without.process(*image_, Renoising::image(*noise_));
  ASSERT_EQ(a.rows.size(), b.rows.size());
  std::size_t bright = 0;
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    if (a.rows[k].m00 > 520) {
      ++bright;
      EXPECT_EQ(a.rows[k].w, 0);
    }
    EXPECT_GE(b.rows[k].w, a.rows[k].w);
  }
  EXPECT_GT(bright, 50u);
  EXPECT_GT(b.summary.w_positive, a.summary.w_positive + 50);
}

TEST_F(ReferenceImage, PresetThresholds) {
  // paper_table1: multiples of the measured sigma0 / sigma_v.
  EstimatorOptions opt = testing::reference_options(*psf_);
  opt.fpfs = config::fpfs_preset("paper_table1");
  const Estimator paper(opt);
  const EstimatorSummary& s = paper.summary();
  EXPECT_DOUBLE_EQ(s.cuts.c0, 4 * s.sigmas.sigma0);
  EXPECT_DOUBLE_EQ(s.cuts.omega_r2, 1.6 * s.sigmas.sigma0);
  EXPECT_DOUBLE_EQ(s.cuts.v_min, 0.8 * s.sigmas.sigma_v);
  EXPECT_DOUBLE_EQ(s.cuts.omega_v, 1.6 * s.sigmas.sigma_v);
  EXPECT_DOUBLE_EQ(s.cuts.r2_min, 0.1);
  EXPECT_DOUBLE_EQ(s.cuts.m00_min, 12 * s.sigmas.sigma0);
  EXPECT_DOUBLE_EQ(s.detection.v_min, 0.8 * s.sigmas.sigma_v * 0.04);
  EXPECT_GT(paper.process(*image_, Renoising::image(*noise_)).rows.size(), 100u);
  // anacal071 at zero point 27: absolute values times 10^(-1.2), r2_min included; m00_max not.
  opt = testing::reference_options(*psf_);
  opt.mag_zero = 27;
  const Estimator zp(opt);
  const double ratio = config::zero_point_ratio(27);
  EXPECT_DOUBLE_EQ(zp.summary().cuts.c0, 8.4 * ratio);
  EXPECT_DOUBLE_EQ(zp.summary().cuts.r2_min, 0.1 * ratio);
  EXPECT_DOUBLE_EQ(zp.summary().cuts.omega_r2, 4.8 * ratio);
  EXPECT_DOUBLE_EQ(zp.summary().cuts.v_min, 0.45 * ratio);
  EXPECT_DOUBLE_EQ(zp.summary().cuts.omega_v, 0.9 * ratio);
  EXPECT_EQ(zp.summary().cuts.m00_max, 500.0);
}

TEST_F(ReferenceImage, TableHasAnaCalColumnsThenAdditions) {
  const Estimator est(testing::reference_options(*psf_));
  const Result r = est.process(*image_, Renoising::image(*noise_));
  const io::Table t = make_table(r.rows);
  const std::vector<std::string> expected = {
      "y", "x", "fpfs_e1", "fpfs_de1_dg1", "fpfs_e2", "fpfs_de2_dg2", "fpfs_q1", "fpfs_dq1_dg1", "fpfs_q2",
      "fpfs_dq2_dg2", "fpfs_w", "fpfs_dw_dg1", "fpfs_dw_dg2", "fpfs_m00", "fpfs_dm00_dg1", "fpfs_dm00_dg2",
      "fpfs_m20", "fpfs_dm20_dg1", "fpfs_dm20_dg2", "fpfs_flux", "fpfs_snr", "fpfs_flag"};
  ASSERT_EQ(t.columns().size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(t.columns()[k].name, expected[k]);
    if (expected[k] == "fpfs_flag") {
      ASSERT_TRUE(std::holds_alternative<std::vector<std::int32_t>>(t.columns()[k].data));
      for (std::int32_t f : std::get<std::vector<std::int32_t>>(t.columns()[k].data)) EXPECT_EQ(f, 0);
      continue;
    }
    EXPECT_TRUE(std::holds_alternative<std::vector<double>>(t.columns()[k].data)) << expected[k];
  }
  EXPECT_EQ(t.num_rows(), r.rows.size());
  EXPECT_EQ(t.at("y").unit, "pix");
  EXPECT_EQ(t.at("x").unit, "pix");
  EXPECT_EQ(t.at("fpfs_m00").unit, "arcsec-2");
  EXPECT_EQ(t.at("fpfs_dm20_dg2").unit, "arcsec-2");
  EXPECT_EQ(t.at("fpfs_e1").unit, "");
  EXPECT_NE(t.at("fpfs_flux").description.find("point sources"), std::string::npos);
  const std::vector<double> w = t.as_double("fpfs_w"), flux = t.as_double("fpfs_flux"), snr = t.as_double("fpfs_snr");
  for (std::size_t k = 0; k < r.rows.size(); ++k) {
    EXPECT_EQ(w[k], r.rows[k].w);
    EXPECT_DOUBLE_EQ(flux[k], 2 * std::numbers::pi * 0.52 * 0.52 * r.rows[k].m00);
    EXPECT_DOUBLE_EQ(snr[k], r.rows[k].m00 / est.summary().sigmas.sigma0);
  }
}

}  // namespace
}  // namespace anacal::fpfs

namespace anacal::fpfs {
namespace {

TEST(Detection, FindsGalaxiesOnAnOddNonSquareImage) {
  // Bright round galaxies on a 301 x 517 noise image: each gives a detection within a pixel of its
  // centre (detections are integer pixels), and nothing is detected within `bound` of the edges.
  EstimatorOptions opt;
  opt.psf = testing::gaussian_psf(64, 1.5);
  opt.pixel_scale = 0.2;
  opt.noise_variance = 0.04;
  const Estimator est(opt);
  core::ImageD image = generate_noise_image(301, 517, opt.noise_variance, 11);
  const std::vector<Position> truth = {{60.2, 70.4}, {150.0, 260.0}, {240.7, 450.3}, {100.4, 480.1}};
  for (const Position& p : truth) testing::add_gaussian(image, p.y, p.x, 5.0, 5.0, 0.0, 400);
  const Result r = est.process(image, Renoising::seed(3));
  for (const Position& p : truth) {
    bool found = false;
    for (const FpfsRow& row : r.rows) found = found || (std::abs(row.y - p.y) <= 1 && std::abs(row.x - p.x) <= 1);
    EXPECT_TRUE(found) << "no detection near (" << p.y << ", " << p.x << ")";
  }
  for (const FpfsRow& row : r.rows) {
    EXPECT_GT(row.y, 35);
    EXPECT_LT(row.y, 301 - 35);
    EXPECT_GT(row.x, 35);
    EXPECT_LT(row.x, 517 - 35);
  }
  EXPECT_LE(r.rows.size(), truth.size() * 3);
  EXPECT_EQ(r.summary.patches, 2 * 3);
  EXPECT_EQ(r.summary.estimator.sigmas.sigma0, est.summary().sigmas.sigma0);

  // The run's effective values as header cards.
  io::Header h;
  add_header_cards(h, est.summary(), &r.summary);
  EXPECT_EQ(h.get_double("FPSIGMA0"), est.summary().sigmas.sigma0);
  EXPECT_EQ(h.get_int("FPKSTEPS"), est.summary().kernel.kmax.steps);
  EXPECT_EQ(h.get_double("FPM00MAX"), 500.0);
  EXPECT_EQ(h.get_string("FPRENOIS"), "seed");
  EXPECT_EQ(h.get_string("FPSEED"), "3");
  EXPECT_EQ(h.get_int("FPNDET"), static_cast<std::int64_t>(r.rows.size()));
}

}  // namespace
}  // namespace anacal::fpfs

namespace anacal::fpfs {
namespace {

// Finite but extreme pixels (±1e306) overflow a stamp's FFT: those rows used to carry NaN moments
// with w > 0 and made g1 = g2 = NaN. Now such a row is flagged and zero-weighted with finite
// values, counted in the summary, and rows elsewhere are bit-identical to a run without it.
TEST(ExtremePixels, RowsWithNonFiniteMomentsAreFlaggedAndZeroWeighted) {
  EstimatorOptions opt;
  opt.psf = testing::gaussian_psf(64, 1.5);
  opt.pixel_scale = 0.2;
  opt.noise_variance = 0.04;
  const Estimator est(opt);
  core::ImageD clean = generate_noise_image(301, 517, opt.noise_variance, 11);
  testing::add_gaussian(clean, 150.0, 100.0, 5.0, 5.0, 0.0, 400);
  core::ImageD image = clean;
  image(150, 400) = 1e306;
  image(150, 401) = -1e306;
  const std::vector<Position> forced = {{150.0, 100.0}, {150.0, 400.0}};
  const Result r = est.process(image, Renoising::none(), &forced);
  const Result reference = est.process(clean, Renoising::none(), &forced);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].flag, 0);
  EXPECT_EQ(std::memcmp(&r.rows[0], &reference.rows[0], offsetof(FpfsRow, flag)), 0) << "the normal row changed";
  const FpfsRow& bad = r.rows[1];
  EXPECT_EQ(bad.flag, kFlagNonFinite);
  EXPECT_EQ(bad.w, 0.0);
  EXPECT_EQ(bad.dw_dg1, 0.0);
  EXPECT_EQ(bad.dw_dg2, 0.0);
  for (double v : {bad.e1, bad.de1_dg1, bad.e2, bad.de2_dg2, bad.m00, bad.m20, bad.flux, bad.snr})
    EXPECT_TRUE(std::isfinite(v));
  EXPECT_EQ(r.summary.flagged, 1u);
  EXPECT_EQ(reference.summary.flagged, 0u);
  const ShearEstimate s = estimate_shear(r.rows);
  const ShearEstimate s_ref = estimate_shear(reference.rows);
  EXPECT_EQ(s.g1, s_ref.g1);
  EXPECT_EQ(s.g2, s_ref.g2);

  // With detection: every row is finite, and every flagged row has zero weight.
  const Result detected = est.process(image, Renoising::none());
  for (const FpfsRow& row : detected.rows) {
    EXPECT_TRUE(std::isfinite(row.w) && std::isfinite(row.e1) && std::isfinite(row.m00));
    if (row.flag) EXPECT_EQ(row.w, 0.0);
  }
  const io::Table t = make_table(r.rows);
  EXPECT_EQ(std::get<std::vector<std::int32_t>>(t.at("fpfs_flag").data), (std::vector<std::int32_t>{0, 1}));
}

TEST(ExtremePixels, NoUsableRowMeansNoEstimate) {
  const ShearEstimate none = estimate_shear({});
  EXPECT_FALSE(none.usable());
  EXPECT_TRUE(std::isnan(none.g1));
  FpfsRow zero{};
  zero.e1 = 0.3;
  zero.de1_dg1 = 1.0;
  const ShearEstimate zero_weight = estimate_shear({zero});
  EXPECT_FALSE(zero_weight.usable());
  EXPECT_EQ(zero_weight.rows, 1u);
}

}  // namespace
}  // namespace anacal::fpfs
