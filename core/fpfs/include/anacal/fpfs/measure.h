#pragma once
// Per-source measurement (fpfs.md §4.3): the modes of a stamp are weighted half-plane sums
//   M_z = s^-2 sum_k w_k Re[K_z(k) / P(k) F(k) e^{i(ky dy + kx dx)}]
// over the k points where the kernels survive both cuts (|k| <= kmax in rad/pixel and <= k_lim in
// rad/arcsec), about a thousand of the N (N/2 + 1) for the default settings. SparseKernels keeps
// only those points, with K/P and w_k folded in, once per PSF (and once for the rotated PSF).
#include <cstdint>
#include <vector>

#include "anacal/core/image.h"
#include "anacal/fpfs/kernels.h"

namespace anacal::fpfs {

class SparseKernels {
 public:
  SparseKernels() = default;
  // `deconvolution` = deconvolution_factors(P, pixel_scale, kmax.klim) on the kernels' grid.
  SparseKernels(const KernelBank& kernels, const HalfPlane& deconvolution);

  int npix() const { return npix_; }
  int num_modes() const { return num_modes_; }
  int num_points() const { return static_cast<int>(index_.size()); }

  // Scratch space for measure(); one per thread.
  struct Workspace {
    std::vector<double> gathered;  // 2 per point: Re, Im of F (times the phase)
    std::vector<Complex> row_phase, col_phase;
  };

  // `stamp_ft` is the r2c transform of the N x N stamp whose index (N/2, N/2) holds the pixel the
  // source was rounded to; (dy, dx) = position - that pixel. Writes num_modes() values.
  void measure(const Complex* stamp_ft, double dy, double dx, double* modes, Workspace& workspace) const;

 private:
  int npix_ = 0;
  int num_modes_ = 0;
  double inv_scale2_ = 0;
  std::vector<std::int32_t> index_;  // flat half-plane index of each point
  std::vector<std::int32_t> row_, col_;
  // Per point: num_modes coefficients for Re F, then num_modes for Im F (= -Im(w K/P)).
  std::vector<double> coeff_;
};

// Copies the n x n stamp with image pixel (yc, xc) at index (n/2, n/2); pixels outside the image are 0.
void extract_stamp(const core::ImageD& image, std::int64_t yc, std::int64_t xc, int n, double* out);

}  // namespace anacal::fpfs
