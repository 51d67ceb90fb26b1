#pragma once
// Per-source measurement (docs/design/fpfs.md §4.3): the modes of a stamp are weighted half-plane sums
//   M_z = s^-2 sum_k w_k Re[K_z(k) / P(k) F(k) e^{i(ky dy + kx dx)}]
// over the k points where the kernels survive both cuts (|k| <= kmax in rad/pixel and <= k_lim in
// rad/arcsec), about a thousand of the N (N/2 + 1) for the default settings. SparseKernels keeps
// only those points: the kernel values (real for the shapelet modes, complex for the detection
// modes) once, and per PSF only the factor w_k / P(k), so measuring the image (P) and the renoising
// image (rotated P) share the kernel tables, which then stay in cache.
#include <cstdint>
#include <vector>

#include "anacal/core/image.h"
#include "anacal/fpfs/kernels.h"

namespace anacal::fpfs {

class SparseKernels {
 public:
  SparseKernels() = default;
  // Keeps the points where `deconvolution` (deconvolution_factors(P, s, kmax.klim) on the kernels'
  // grid: zero beyond k_lim) and at least one kernel are nonzero.
  SparseKernels(const KernelBank& kernels, const HalfPlane& deconvolution);

  int npix() const { return npix_; }
  int num_modes() const { return num_modes_; }
  int num_points() const { return static_cast<int>(index_.size()); }

  // w_k * deconvolution(k) at the kept points, for one PSF.
  std::vector<Complex> point_factors(const HalfPlane& deconvolution) const;

  // Scratch space for measure(); one per thread.
  struct Workspace {
    std::vector<double> h;  // 2 per point: Re, Im of F w / P (times the phase)
    std::vector<Complex> row_phase, col_phase;
  };

  // `stamp_ft` is the r2c transform of the N x N stamp whose index (N/2, N/2) holds the pixel the
  // source was rounded to; (dy, dx) = position - that pixel; `factors` from point_factors().
  // Writes num_modes() values.
  void measure(const Complex* stamp_ft, double dy, double dx, const std::vector<Complex>& factors, double* modes,
               Workspace& workspace) const;

 private:
  int npix_ = 0;
  int num_modes_ = 0;
  double inv_scale2_ = 0;
  std::vector<std::int32_t> index_;  // flat half-plane index of each point
  std::vector<std::int32_t> row_, col_;
  // Shapelet kernels (real): [block of 4 modes][point][4]. Detection kernels (complex):
  // [block of 4 modes][point][4 x Re K, 4 x -Im K].
  std::vector<double> shapelet_coeff_, detection_coeff_;
};

// Copies the n x n stamp with image pixel (yc, xc) at index (n/2, n/2); pixels outside the image are 0.
void extract_stamp(const core::ImageD& image, std::int64_t yc, std::int64_t xc, int n, double* out);

}  // namespace anacal::fpfs
