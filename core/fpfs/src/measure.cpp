#include "anacal/fpfs/measure.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "anacal/core/error.h"

namespace anacal::fpfs {
namespace {

constexpr int kBlock = 4;  // modes per pass: their accumulators stay in registers

// modes[z] = scale * sum_p K_z(p) Re h(p), for real kernels.
void real_dot(const double* coeff, const double* h, int npoints, int nmodes, double scale, double* modes) {
  for (int block = 0; block < nmodes / kBlock; ++block) {
    double acc[kBlock] = {};
    const double* c = coeff + static_cast<std::size_t>(block) * npoints * kBlock;
    for (int p = 0; p < npoints; ++p, c += kBlock) {
      const double hr = h[2 * p];
      for (int q = 0; q < kBlock; ++q) acc[q] += c[q] * hr;
    }
    for (int q = 0; q < kBlock; ++q) modes[block * kBlock + q] = acc[q] * scale;
  }
}

// modes[z] = scale * sum_p Re(K_z(p) h(p)), for complex kernels.
void complex_dot(const double* coeff, const double* h, int npoints, int nmodes, double scale, double* modes) {
  for (int block = 0; block < nmodes / kBlock; ++block) {
    double acc[kBlock] = {};
    const double* c = coeff + static_cast<std::size_t>(block) * npoints * 2 * kBlock;
    for (int p = 0; p < npoints; ++p, c += 2 * kBlock) {
      const double hr = h[2 * p], hi = h[2 * p + 1];
      for (int q = 0; q < kBlock; ++q) acc[q] += c[q] * hr + c[kBlock + q] * hi;
    }
    for (int q = 0; q < kBlock; ++q) modes[block * kBlock + q] = acc[q] * scale;
  }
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
      if (deconvolution(j, i) == Complex(0.0, 0.0)) continue;
      bool any = false;
      for (const HalfPlane& k : kernels.kernels) any = any || k(j, i) != Complex(0.0, 0.0);
      if (!any) continue;
      index_.push_back(j * nkx + i);
      row_.push_back(j);
      col_.push_back(i);
    }
  const int np = num_points();
  shapelet_coeff_.assign(static_cast<std::size_t>(np) * kNumShapeletModes, 0.0);
  for (int p = 0; p < np; ++p)
    for (int z = 0; z < kNumShapeletModes; ++z)  // the shapelet kernels are real functions of k
      shapelet_coeff_[(static_cast<std::size_t>(z / kBlock) * np + p) * kBlock + z % kBlock] =
          kernels.kernels[z].values[index_[p]].real();
  if (num_modes_ == kNumModes) {
    constexpr int nd = kNumModes - kNumShapeletModes;
    detection_coeff_.assign(static_cast<std::size_t>(np) * 2 * nd, 0.0);
    for (int p = 0; p < np; ++p)
      for (int z = 0; z < nd; ++z) {
        const Complex k = kernels.kernels[kNumShapeletModes + z].values[index_[p]];
        double* c = detection_coeff_.data() + (static_cast<std::size_t>(z / kBlock) * np + p) * 2 * kBlock;
        c[z % kBlock] = k.real();
        c[kBlock + z % kBlock] = -k.imag();
      }
  }
}

std::vector<Complex> SparseKernels::point_factors(const HalfPlane& deconvolution) const {
  if (deconvolution.ny != npix_ || deconvolution.nx != npix_)
    core::fail(core::ErrorCode::kInternal, "SparseKernels: deconvolution grid differs from the kernels'");
  std::vector<Complex> out(index_.size());
  for (std::size_t p = 0; p < index_.size(); ++p) {
    const double w = (col_[p] == 0 || col_[p] == npix_ / 2) ? 1.0 : 2.0;
    out[p] = w * deconvolution.values[index_[p]];
  }
  return out;
}

void SparseKernels::measure(const Complex* stamp_ft, double dy, double dx, const std::vector<Complex>& factors,
                            double* modes, Workspace& ws) const {
  const int np = num_points();
  if (static_cast<int>(factors.size()) != np) core::fail(core::ErrorCode::kInternal, "SparseKernels: factor count");
  ws.h.resize(2 * static_cast<std::size_t>(np));
  double* h = ws.h.data();
  const bool shifted = dy != 0 || dx != 0;
  if (shifted) {
    // e^{i(ky dy + kx dx)} = row factor * column factor, with ky = +pi on row N/2.
    const double dk = 2.0 * std::numbers::pi / npix_;
    ws.row_phase.resize(npix_);
    ws.col_phase.resize(npix_ / 2 + 1);
    for (int j = 0; j < npix_; ++j) ws.row_phase[j] = std::polar(1.0, dk * (j <= npix_ / 2 ? j : j - npix_) * dy);
    for (int i = 0; i <= npix_ / 2; ++i) ws.col_phase[i] = std::polar(1.0, dk * i * dx);
  }
  for (int p = 0; p < np; ++p) {
    Complex f = stamp_ft[index_[p]];
    if (shifted) f *= ws.row_phase[row_[p]] * ws.col_phase[col_[p]];
    const Complex v = f * factors[p];
    h[2 * p] = v.real();
    h[2 * p + 1] = v.imag();
  }
  real_dot(shapelet_coeff_.data(), h, np, kNumShapeletModes, inv_scale2_, modes);
  if (num_modes_ == kNumModes)
    complex_dot(detection_coeff_.data(), h, np, kNumModes - kNumShapeletModes, inv_scale2_, modes + kNumShapeletModes);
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
