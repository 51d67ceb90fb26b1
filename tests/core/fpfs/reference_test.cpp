// Agreement with AnaCal 0.7.1+ (474c68e) on the three reference datasets (reference/README.md):
// the same detections in the same order, every fpfs_* column within max(1e-6 |ref|, 1e-9), and the
// shear estimates within 1e-6.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "anacal/core/error.h"
#include "anacal/fpfs/estimator.h"
#include "fpfs_test_util.h"

namespace anacal::fpfs {
namespace {

using testing::read_csv;
using testing::read_reference_image;
using testing::reference_path;

struct Dataset {
  const char* name;
  const char* image;  // relative to reference/fpfs
  const char* noise;  // nullptr: no renoising
};

const Dataset kDatasets[] = {
    {"isolated_exp", "isolated_exp/image.fits", "isolated_exp/noise.fits"},
    {"isolated_exp_noiseless", "isolated_exp_noiseless/image.fits", "isolated_exp/noise.fits"},
    {"no_renoise", "isolated_exp/image.fits", nullptr},
};

double row_value(const FpfsRow& r, const std::string& column) {
  static const std::map<std::string, double FpfsRow::*> fields = {
      {"y", &FpfsRow::y},           {"x", &FpfsRow::x},
      {"fpfs_e1", &FpfsRow::e1},    {"fpfs_de1_dg1", &FpfsRow::de1_dg1},
      {"fpfs_e2", &FpfsRow::e2},    {"fpfs_de2_dg2", &FpfsRow::de2_dg2},
      {"fpfs_q1", &FpfsRow::q1},    {"fpfs_dq1_dg1", &FpfsRow::dq1_dg1},
      {"fpfs_q2", &FpfsRow::q2},    {"fpfs_dq2_dg2", &FpfsRow::dq2_dg2},
      {"fpfs_w", &FpfsRow::w},      {"fpfs_dw_dg1", &FpfsRow::dw_dg1},
      {"fpfs_dw_dg2", &FpfsRow::dw_dg2}, {"fpfs_m00", &FpfsRow::m00},
      {"fpfs_dm00_dg1", &FpfsRow::dm00_dg1}, {"fpfs_dm00_dg2", &FpfsRow::dm00_dg2},
      {"fpfs_m20", &FpfsRow::m20},  {"fpfs_dm20_dg1", &FpfsRow::dm20_dg1},
      {"fpfs_dm20_dg2", &FpfsRow::dm20_dg2}};
  return r.*fields.at(column);
}

class ReferenceAgreement : public ::testing::TestWithParam<Dataset> {};

TEST_P(ReferenceAgreement, SameDetectionsAndColumnsAsAnaCal) {
  const Dataset& ds = GetParam();
  const std::string dir = ds.name;
  const core::ImageD image = read_reference_image(ds.image);
  const core::ImageD psf = read_reference_image(dir + "/psf.fits");
  core::ImageD noise;
  if (ds.noise) noise = read_reference_image(ds.noise);
  const testing::Csv ref = read_csv(reference_path(dir + "/anacal_catalog.csv"));
  ASSERT_GT(ref.rows.size(), 100u);

  const Estimator est(testing::reference_options(psf));
  EXPECT_EQ(est.summary().kernel.kmax.steps, 25);
  EXPECT_NEAR(est.summary().sigmas.sigma0, 4.325052559084061, 1e-12);
  EXPECT_NEAR(est.summary().sigmas.sigma_v, 1.7462306679144393, 1e-12);

  const Result result = est.process(image, ds.noise ? Renoising::image(noise) : Renoising::none(), nullptr, {.threads = 2});

  // The same pixels, in the same order.
  ASSERT_EQ(result.rows.size(), ref.rows.size()) << ds.name;
  const int cy = ref.column("y"), cx = ref.column("x");
  ASSERT_GE(cy, 0);
  ASSERT_GE(cx, 0);
  std::set<std::pair<int, int>> mine, theirs;
  for (const FpfsRow& r : result.rows) mine.insert({static_cast<int>(r.y), static_cast<int>(r.x)});
  for (const auto& r : ref.rows) theirs.insert({static_cast<int>(r[cy]), static_cast<int>(r[cx])});
  EXPECT_EQ(mine, theirs) << ds.name;
  for (std::size_t k = 0; k < ref.rows.size(); ++k) {
    EXPECT_EQ(result.rows[k].y, ref.rows[k][cy]) << "row " << k;
    EXPECT_EQ(result.rows[k].x, ref.rows[k][cx]) << "row " << k;
  }

  // Every column within the comparison rule.
  double worst_ratio = 0, worst_rel = 0;
  std::string worst_column;
  int violations = 0;
  for (std::size_t c = 0; c < ref.names.size(); ++c) {
    const std::string& name = ref.names[c];
    if (name == "y" || name == "x") continue;
    ASSERT_EQ(name.rfind("fpfs_", 0), 0u) << "unexpected reference column " << name;
    for (std::size_t k = 0; k < ref.rows.size(); ++k) {
      const double b = ref.rows[k][c], a = row_value(result.rows[k], name);
      const double err = std::abs(a - b), tol = std::max(1e-6 * std::abs(b), 1e-9);
      if (!(err <= tol)) {
        ++violations;
        ADD_FAILURE() << ds.name << " row " << k << " " << name << ": " << a << " vs AnaCal " << b;
      }
      if (err / tol > worst_ratio) {
        worst_ratio = err / tol;
        worst_column = name;
      }
      if (b != 0) worst_rel = std::max(worst_rel, err / std::abs(b));
    }
  }
  EXPECT_EQ(violations, 0);
  std::printf("[ %s ] %zu detections; worst |diff|/tol = %.3g (%s); worst relative difference %.3g\n", ds.name,
              result.rows.size(), worst_ratio, worst_column.c_str(), worst_rel);

  // Shear estimates.
  std::ifstream in(reference_path(dir + "/anacal_summary.json"));
  const nlohmann::json summary = nlohmann::json::parse(in);
  const ShearEstimate g = estimate_shear(result.rows);
  EXPECT_EQ(g.rows, summary["n_detections"].get<std::size_t>());
  EXPECT_EQ(g.w_positive, summary["n_w_positive"].get<std::size_t>());
  EXPECT_EQ(result.summary.w_positive, summary["n_w_positive"].get<std::size_t>());
  EXPECT_NEAR(g.g1, summary["g1_estimate"].get<double>(), 1e-6);
  EXPECT_NEAR(g.g2, summary["g2_estimate"].get<double>(), 1e-6);
  EXPECT_NEAR(g.sum_r11, summary["sum_R11"].get<double>(), 1e-6 * std::abs(summary["sum_R11"].get<double>()));
  std::printf("[ %s ] g1 = %.12g (AnaCal %.12g), g2 = %.12g (AnaCal %.12g)\n", ds.name, g.g1,
              summary["g1_estimate"].get<double>(), g.g2, summary["g2_estimate"].get<double>());
}

INSTANTIATE_TEST_SUITE_P(AnaCal071, ReferenceAgreement, ::testing::ValuesIn(kDatasets),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(ReferenceCheckValues, KmaxAndNoiseSigmas) {
  const core::ImageD psf = read_reference_image("isolated_exp/psf.fits");
  const Estimator est(testing::reference_options(psf));
  const EstimatorSummary& s = est.summary();
  EXPECT_EQ(s.kernel.kmax.steps, 25);
  EXPECT_NEAR(s.kernel.kmax.raw_steps, 25.1794, 1e-4);
  EXPECT_DOUBLE_EQ(s.kernel.kmax.kmax, 2.454369260617026);
  EXPECT_DOUBLE_EQ(s.kernel.kmax.klim, 12.271846303085129);
  EXPECT_NEAR(s.sigmas.sigma0, 4.325052559084061, 1e-12);
  EXPECT_NEAR(s.sigmas.sigma_v, 1.7462306679144393, 1e-12);
  for (double v : s.sigmas.sigma_vi) EXPECT_NEAR(v, s.sigmas.sigma_v, 1e-9);
  // The thresholds that follow (notes §5).
  EXPECT_NEAR(s.cuts.m00_min, 51.9006, 1e-4);
  EXPECT_NEAR(s.cuts.omega_m00, 6.92008, 1e-5);
  EXPECT_NEAR(s.detection.min_value, 1.38402, 1e-5);
  EXPECT_DOUBLE_EQ(s.cuts.c0, 8.4);
  EXPECT_EQ(s.cuts.m00_max, 500.0);

  // sigma scales as sqrt(V): V = 0.1369 gives 2.68621 and 1.08455.
  EstimatorOptions opt = testing::reference_options(psf);
  opt.noise_variance = 0.1369;
  const Estimator low(opt);
  EXPECT_NEAR(low.summary().sigmas.sigma0, 2.68621, 1e-5);
  EXPECT_NEAR(low.summary().sigmas.sigma_v, 1.08455, 1e-5);
}

}  // namespace
}  // namespace anacal::fpfs
