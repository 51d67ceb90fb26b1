#pragma once
// Peak detection on overlapping patches (docs/design/fpfs.md §6, fpfs-anacal-notes.md §6). The image is tiled
// into 256 x 256 patches overlapping by 64 px, centred on the image; each patch is deconvolved by the
// PSF (centred at index 0), smoothed by exp(-k^2 sigma_h^2 / 2) within k_lim, and searched in its
// interior (32 px margin). The interiors tile the image exactly once. With a renoising image, its
// patch is smoothed with the 90-degree-rotated PSF and added in k space: two r2c and one c2r per
// patch, or one r2c of the summed patches when the PSF is 90-degree symmetric.
#include <cstdint>
#include <vector>

#include "anacal/core/fft.h"
#include "anacal/core/image.h"
#include "anacal/fpfs/types.h"

namespace anacal::fpfs {

struct PatchGrid {
  static constexpr int kPatch = 256;
  static constexpr int kOverlap = 64;
  static constexpr int kStride = kPatch - kOverlap;
  static constexpr int kMargin = kOverlap / 2;  // AnaCal: max(overlap / 2, 3)

  std::int64_t ny = 0, nx = 0;    // image size
  int rows = 0, cols = 0;         // patches: ceil(n / stride) per axis
  std::int64_t pad_y = 0, pad_x = 0;  // (rows * stride + overlap - ny) / 2 (odd remainder on the high side)

  int count() const { return rows * cols; }
  // Image pixel at patch index (kPatch/2, kPatch/2) of patch (row j, column i).
  std::int64_t centre_y(int j) const { return static_cast<std::int64_t>(kStride) * j + kPatch / 2 - pad_y; }
  std::int64_t centre_x(int i) const { return static_cast<std::int64_t>(kStride) * i + kPatch / 2 - pad_x; }
};

PatchGrid make_patch_grid(std::int64_t ny, std::int64_t nx);

// Candidate cuts on the smoothed patch, in smoothed-pixel units (mode units times s^2).
struct DetectionCuts {
  double min_value = 0;  // S > fthres sigma0 s^2
  double v_min = 0;      // neighbour smoothstep centre, v_min s^2
  double omega_v = 0;    // and half width, omega_v s^2
  double min_wdet = 0;   // product of the 4 neighbour smoothsteps > pthres - 0.04 - 0.02
  int bound = 0;         // bound < y < ny - bound, and the same for x
};

// Relative agreement of the image and noise filters (PSF and 90-degree-rotated PSF) below which a
// renoised patch is smoothed as one sum image (one transform fewer); the smoothed values then differ
// from the two-filter sum by about this fraction at most.
inline constexpr double kSharedFilterTolerance = 1e-12;

class PatchDetector {
 public:
  // `psf`: the N x N stamp PSF (centre at N/2); `klim` in rad/arcsec. With `rotated_noise_filter`,
  // also prepares the filter for a renoising image (the PSF transform rotated by 90 degrees).
  PatchDetector(const core::ImageD& psf, double pixel_scale, double sigma_arcsec, double klim, bool rotated_noise_filter);

  struct Workspace {
    core::FftwArray<double> real;
    core::FftwArray<Complex> image_ft, noise_ft;
  };
  Workspace make_workspace() const;
  bool shared_filter() const { return shared_filter_; }

  // The smoothed patch (row j, column i) of `image` (+ `noise`, may be null) into workspace.real,
  // kPatch x kPatch in patch coordinates.
  void smooth(const core::ImageD& image, const core::ImageD* noise, const PatchGrid& grid, int j, int i,
              Workspace& workspace) const;

  // Appends the candidates of the patch interior (row-major within the patch) to `out`.
  static void find_candidates(const PatchGrid& grid, int j, int i, const DetectionCuts& cuts, const double* smoothed,
                              std::vector<Position>& out);

 private:
  std::vector<Complex> image_filter_, noise_filter_;  // deconvolution x Gaussian / kPatch^2
  std::vector<int> band_;  // per row: filters are 0 from this column on
  bool shared_filter_ = false;  // the two filters agree to kSharedFilterTolerance
};

}  // namespace anacal::fpfs
