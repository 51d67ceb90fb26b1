// Measurement with a PSF that varies across the field (ProcessOptions::psf_model, AnaCal's
// psf_object; reference/fpfs/MASKS_AND_PSF.md §4): a constant model changes no bit, the result does
// not depend on the thread count, detections never depend on the model, and the 3x3 grid of
// reference/fpfs/varying_psf gives AnaCal's catalogue and cells.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>

#include "anacal/core/error.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/psf/grid_psf.h"
#include "fpfs_test_util.h"

namespace anacal::fpfs {
namespace {

using testing::read_csv;
using testing::read_reference_image;
using testing::reference_path;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Every double of the row, bit for bit (FpfsRow is doubles plus the flag).
void expect_rows_identical(const std::vector<FpfsRow>& a, const std::vector<FpfsRow>& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(FpfsRow)), 0) << "rows differ in some bit";
}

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

struct Inputs {
  core::ImageD image = read_reference_image("isolated_exp/image.fits");
  core::ImageD noise = read_reference_image("isolated_exp/noise.fits");
  core::ImageD psf = read_reference_image("varying_psf/psf.fits");
};

const Inputs& inputs() {
  static const Inputs in;
  return in;
}

const psf::GridPsfFile& reference_grid() {
  static const psf::GridPsfFile grid = psf::read_grid_psf(reference_path("varying_psf/psf_grid.json"), 64);
  return grid;
}

TEST(PsfModel, ConstantModelChangesNoBitIncludingExtraKernels) {
  const Inputs& in = inputs();
  EstimatorOptions opt = testing::reference_options(in.psf);
  opt.fpfs.sigma_shapelets1 = 0.6;  // the extra kernels are measured with the model too
  const Estimator est(opt);
  const Result plain = est.process(in.image, Renoising::image(in.noise), nullptr, {.threads = 2});
  const psf::ConstantPsf constant(in.psf);
  const Result with = est.process(in.image, Renoising::image(in.noise), nullptr, {.threads = 2, .psf_model = &constant});
  expect_rows_identical(plain.rows, with.rows);
  ASSERT_EQ(plain.extra.size(), 1u);
  ASSERT_EQ(with.extra.size(), 1u);
  ASSERT_EQ(plain.extra[0].shapes.size(), with.extra[0].shapes.size());
  EXPECT_EQ(std::memcmp(plain.extra[0].shapes.data(), with.extra[0].shapes.data(),
                        plain.extra[0].shapes.size() * sizeof(FpfsShape)), 0);
  EXPECT_TRUE(plain.psf_cells.empty());
  EXPECT_EQ(with.psf_cells, std::vector<std::int64_t>(with.rows.size(), 0));
}

TEST(PsfModel, GridOfTheAveragePsfChangesNoBit) {
  const Inputs& in = inputs();
  const Estimator est(testing::reference_options(in.psf));
  const psf::GridPsf same(reference_grid().model.layout(), std::vector<core::ImageD>(9, in.psf));
  const Result plain = est.process(in.image, Renoising::image(in.noise), nullptr, {.threads = 1});
  const Result with = est.process(in.image, Renoising::image(in.noise), nullptr, {.threads = 1, .psf_model = &same});
  expect_rows_identical(plain.rows, with.rows);
}

TEST(PsfModel, ThreadCountChangesNoBit) {
  const Inputs& in = inputs();
  const Estimator est(testing::reference_options(in.psf));
  const psf::GridPsf& grid = reference_grid().model;
  const Result one = est.process(in.image, Renoising::image(in.noise), nullptr, {.threads = 1, .psf_model = &grid});
  const Result three = est.process(in.image, Renoising::image(in.noise), nullptr, {.threads = 3, .psf_model = &grid});
  expect_rows_identical(one.rows, three.rows);
  EXPECT_EQ(one.psf_cells, three.psf_cells);
}

TEST(PsfModel, ModelChangesMeasurementButNotDetections) {
  const Inputs& in = inputs();
  const Estimator est(testing::reference_options(in.psf));
  const Result plain = est.process(in.image, Renoising::image(in.noise), nullptr, {.threads = 2});
  const Result with = est.process(in.image, Renoising::image(in.noise), nullptr,
                                  {.threads = 2, .psf_model = &reference_grid().model});
  ASSERT_EQ(plain.rows.size(), with.rows.size());
  int e_changed = 0, w_changed = 0;
  for (std::size_t k = 0; k < plain.rows.size(); ++k) {
    EXPECT_EQ(plain.rows[k].y, with.rows[k].y);
    EXPECT_EQ(plain.rows[k].x, with.rows[k].x);
    e_changed += !same_bits(plain.rows[k].e1, with.rows[k].e1);
    w_changed += !same_bits(plain.rows[k].w, with.rows[k].w);
  }
  EXPECT_EQ(e_changed, static_cast<int>(plain.rows.size()));
  // fpfs_w uses the per-source v modes: it changes wherever it is not saturated at 0 or 1.
  EXPECT_GT(w_changed, 0);
}

TEST(PsfModel, WrongSizeOrBadPlaneIsRefusedNamingTheCell) {
  const Inputs& in = inputs();
  const Estimator est(testing::reference_options(in.psf));
  const psf::ConstantPsf small(core::ImageD(32, 32, 1.0 / 1024));
  try {
    est.process(in.image, Renoising::none(), nullptr, {.threads = 1, .psf_model = &small});
    FAIL() << "a 32x32 model for 64x64 stamps was accepted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("npix"), std::string::npos) << e.what();
  }
  // A plane of negative sum is refused by GridPsf itself, before any measurement.
  std::vector<core::ImageD> planes(9, in.psf);
  for (double& v : planes[4].values()) v = -v;
  EXPECT_THROW(psf::GridPsf(reference_grid().model.layout(), planes), core::Error);
}

TEST(PsfModel, VaryingPsfReferenceSetEqualsAnaCal) {
  const Inputs& in = inputs();
  const Estimator est(testing::reference_options(in.psf));
  const Result result = est.process(in.image, Renoising::image(in.noise), nullptr,
                                    {.threads = 2, .psf_model = &reference_grid().model});
  const testing::Csv ref = read_csv(reference_path("varying_psf/anacal_catalog.csv"));
  ASSERT_EQ(result.rows.size(), ref.rows.size());
  ASSERT_EQ(ref.rows.size(), 232u);
  const int cy = ref.column("y"), cx = ref.column("x");
  int violations = 0;
  double worst = 0;
  for (std::size_t k = 0; k < ref.rows.size(); ++k) {
    ASSERT_EQ(result.rows[k].y, ref.rows[k][cy]) << "row " << k;
    ASSERT_EQ(result.rows[k].x, ref.rows[k][cx]) << "row " << k;
    for (std::size_t c = 0; c < ref.names.size(); ++c) {
      const std::string& name = ref.names[c];
      if (name == "y" || name == "x") continue;
      const double b = ref.rows[k][c], a = row_value(result.rows[k], name);
      const double tol = std::max(1e-6 * std::abs(b), 1e-9);
      worst = std::max(worst, std::abs(a - b) / tol);
      if (!(std::abs(a - b) <= tol)) {
        ++violations;
        if (violations < 10) ADD_FAILURE() << "row " << k << " " << name << ": " << a << " vs AnaCal " << b;
      }
    }
  }
  EXPECT_EQ(violations, 0);
  std::printf("[ varying_psf ] %zu detections; worst |diff|/tol = %.3g\n", result.rows.size(), worst);

  // The cell of every detection is the one AnaCal's BasePsf.draw returned.
  const testing::Csv cells = read_csv(reference_path("varying_psf/anacal_psf_cell.csv"));
  ASSERT_EQ(cells.rows.size(), result.rows.size());
  std::map<std::pair<int, int>, int> anacal_cell;
  for (const auto& r : cells.rows) anacal_cell[{static_cast<int>(r[0]), static_cast<int>(r[1])}] = static_cast<int>(r[2]);
  std::set<std::int64_t> used;
  for (std::size_t k = 0; k < result.rows.size(); ++k) {
    const auto key = std::make_pair(static_cast<int>(result.rows[k].y), static_cast<int>(result.rows[k].x));
    ASSERT_TRUE(anacal_cell.count(key)) << "row " << k;
    EXPECT_EQ(result.psf_cells[k], anacal_cell[key]) << "row " << k;
    used.insert(result.psf_cells[k]);
  }
  EXPECT_EQ(used.size(), 9u);

  std::ifstream in_summary(reference_path("varying_psf/anacal_summary.json"));
  const nlohmann::json summary = nlohmann::json::parse(in_summary);
  const ShearEstimate g = estimate_shear(result.rows);
  EXPECT_EQ(g.w_positive, summary["n_w_positive"].get<std::size_t>());
  EXPECT_NEAR(g.g1, summary["g1_estimate"].get<double>(), 1e-6);
  EXPECT_NEAR(g.g2, summary["g2_estimate"].get<double>(), 1e-6);
}

}  // namespace
}  // namespace anacal::fpfs
