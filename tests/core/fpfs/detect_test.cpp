// Patch tiling and smoothing of the detection stage.
#include <gtest/gtest.h>

#include <cmath>

#include "anacal/fpfs/detect.h"
#include "anacal/fpfs/noise_image.h"
#include "fpfs_test_util.h"

namespace anacal::fpfs {
namespace {

TEST(PatchGrid, AnaCalTiling) {
  const PatchGrid g = make_patch_grid(1024, 1024);  // 6 x 6 patches, padding 96, centres 32, 224, ...
  EXPECT_EQ(g.rows, 6);
  EXPECT_EQ(g.cols, 6);
  EXPECT_EQ(g.pad_y, 96);
  EXPECT_EQ(g.centre_y(0), 32);
  EXPECT_EQ(g.centre_x(1), 224);
  EXPECT_EQ(g.centre_x(5), 992);
  // Interiors [centre - 96, centre + 96) tile [-pad, ...) without gaps; odd remainders pad high.
  const PatchGrid h = make_patch_grid(385, 192);
  EXPECT_EQ(h.rows, 3);
  EXPECT_EQ(h.cols, 1);
  EXPECT_EQ(h.pad_y, (3 * 192 + 64 - 385) / 2);
  EXPECT_EQ(h.pad_x, 32);
  for (int j = 0; j + 1 < h.rows; ++j) EXPECT_EQ(h.centre_y(j + 1) - h.centre_y(j), PatchGrid::kStride);
}

TEST(PatchDetector, SharedFilterOnlyWhenTheRotatedPsfAgrees) {
  // AnaCal's reference PSF is 90-degree symmetric about index 32 on its own 64 grid, but its edge
  // row/column -32 moves to +32 under the rotation on the 256 patch: the filters differ (~5e-5).
  const core::ImageD moffat = testing::read_reference_image("isolated_exp/psf.fits");
  EXPECT_FALSE(PatchDetector(moffat, 0.2, 0.52, 12.27, true).shared_filter());
  // A PSF that vanishes on the edge (e.g. 49 x 49 padded to 64) rotates exactly.
  const core::ImageD gauss = testing::gaussian_psf(64, 1.5);
  const PatchDetector det(gauss, 0.2, 0.52, 12.27, true);
  ASSERT_TRUE(det.shared_filter());
  // Shared path (image + noise in one transform) = the sum of the two smoothed patches.
  const core::ImageD image = generate_noise_image(300, 300, 1.0, 1), noise = generate_noise_image(300, 300, 1.0, 2);
  const PatchGrid grid = make_patch_grid(300, 300);
  PatchDetector::Workspace ws = det.make_workspace();
  det.smooth(image, &noise, grid, 1, 0, ws);
  const std::vector<double> both(ws.real.data(), ws.real.data() + ws.real.size());
  det.smooth(image, nullptr, grid, 1, 0, ws);
  const std::vector<double> a(ws.real.data(), ws.real.data() + ws.real.size());
  det.smooth(noise, nullptr, grid, 1, 0, ws);
  double worst = 0, peak = 0;
  for (std::size_t k = 0; k < both.size(); ++k) {
    worst = std::max(worst, std::abs(both[k] - (a[k] + ws.real[k])));
    peak = std::max(peak, std::abs(both[k]));
  }
  EXPECT_LT(worst, 1e-11 * peak);
}

}  // namespace
}  // namespace anacal::fpfs
