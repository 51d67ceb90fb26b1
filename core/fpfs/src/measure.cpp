#include "anacal/fpfs/measure.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "anacal/core/error.h"

namespace anacal::fpfs {
namespace {

// The dot products: a fixed mode count lets the compiler keep the accumulators in registers and
// vectorise across modes; each mode still sums its points in one fixed order.
template <int M>
void dot_products(const double* coeff, const double* gathered, int npoints, double scale, double* modes) {
  double acc[M] = {};
  for (int p = 0; p < npoints; ++p) {
    const double fr = gathered[2 * p], fi = gathered[2 * p + 1];
    const double* c = coeff + static_cast<std::size_t>(p) * 2 * M;
    for (int z = 0; z < M; ++z) acc[z] += c[z] * fr + c[M + z] * fi;
  }
  for (int z = 0; z < M; ++z) modes[z] = acc[z] * scale;
}

}  // namespace

SparseKernels::SparseKernels(const KernelBank& kernels, const HalfPlane& deconvolution)
    : npix_(kernels.npix), num_modes_(kernels.num_modes()) {
  if (num_modes_ != kNumModes && num_modes_ != kNumShapeletModes)
    core::fail(core::ErrorCode::kInternal, "SparseKernels: unexpected number of kernels");
  if (deconvolution.ny != npix_ || deconvolution.nx != npix_)
    core::fail(core::ErrorCode::kInternal, "SparseKernels: deconvolution grid differs from the kernels'");
  inv_scale2_ = (1.0 / kernels.pixel_scale) / kernels.pixel_scale;
  const int nkx = npix_ / 2 + 1;
  for (int j = 0; j < npix_; ++j)
    for (int i = 0; i < nkx; ++i) {
      const Complex factor = deconvolution(j, i);
      if (factor == Complex(0.0, 0.0)) continue;
      bool any = false;
      for (const HalfPlane& k : kernels.kernels) any = any || k(j, i) != Complex(0.0, 0.0);
      if (!any) continue;
      const double w = (i == 0 || i == npix_ / 2) ? 1.0 : 2.0;
      index_.push_back(j * nkx + i);
      row_.push_back(j);
      col_.push_back(i);
      const std::size_t base = coeff_.size();
      coeff_.resize(base + 2 * num_modes_);
      for (int z = 0; z < num_modes_; ++z) {
        const Complex a = w * (kernels.kernels[z](j, i) * factor);
        coeff_[base + z] = a.real();
        coeff_[base + num_modes_ + z] = -a.imag();
      }
    }
}

void SparseKernels::measure(const Complex* stamp_ft, double dy, double dx, double* modes, Workspace& ws) const {
  const int np = num_points();
  ws.gathered.resize(2 * static_cast<std::size_t>(np));
  double* g = ws.gathered.data();
  if (dy == 0 && dx == 0) {
    for (int p = 0; p < np; ++p) {
      const Complex f = stamp_ft[index_[p]];
      g[2 * p] = f.real();
      g[2 * p + 1] = f.imag();
    }
  } else {
    // e^{i(ky dy + kx dx)} = row factor * column factor, with ky = +pi on row N/2.
    const double dk = 2.0 * std::numbers::pi / npix_;
    ws.row_phase.resize(npix_);
    ws.col_phase.resize(npix_ / 2 + 1);
    for (int j = 0; j < npix_; ++j) ws.row_phase[j] = std::polar(1.0, dk * (j <= npix_ / 2 ? j : j - npix_) * dy);
    for (int i = 0; i <= npix_ / 2; ++i) ws.col_phase[i] = std::polar(1.0, dk * i * dx);
    for (int p = 0; p < np; ++p) {
      const Complex f = stamp_ft[index_[p]] * (ws.row_phase[row_[p]] * ws.col_phase[col_[p]]);
      g[2 * p] = f.real();
      g[2 * p + 1] = f.imag();
    }
  }
  if (num_modes_ == kNumModes)
    dot_products<kNumModes>(coeff_.data(), g, np, inv_scale2_, modes);
  else
    dot_products<kNumShapeletModes>(coeff_.data(), g, np, inv_scale2_, modes);
}

void extract_stamp(const core::ImageD& image, std::int64_t yc, std::int64_t xc, int n, double* out) {
  const std::int64_t y0 = yc - n / 2, x0 = xc - n / 2;
  const std::int64_t xa = std::max<std::int64_t>(x0, 0), xb = std::min<std::int64_t>(x0 + n, image.nx());
  for (int a = 0; a < n; ++a) {
    double* row = out + static_cast<std::size_t>(a) * n;
    const std::int64_t y = y0 + a;
    if (y < 0 || y >= image.ny() || xa >= xb) {
      std::fill_n(row, n, 0.0);
      continue;
    }
    std::fill(row, row + (xa - x0), 0.0);
    std::memcpy(row + (xa - x0), &image(y, xa), sizeof(double) * static_cast<std::size_t>(xb - xa));
    std::fill(row + (xb - x0), row + n, 0.0);
  }
}

}  // namespace anacal::fpfs
