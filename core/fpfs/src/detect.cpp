#include "anacal/fpfs/detect.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/fpfs/psf_fourier.h"
#include "anacal/fpfs/smoothstep.h"

namespace anacal::fpfs {
namespace {

constexpr int kN = PatchGrid::kPatch;

int patches_along(std::int64_t n) { return static_cast<int>((n + PatchGrid::kStride - 1) / PatchGrid::kStride); }

// Copies the kN x kN patch centred on image pixel (yc, xc); outside pixels are 0.
void extract_patch(const core::ImageD& image, std::int64_t yc, std::int64_t xc, double* out) {
  const std::int64_t y0 = yc - kN / 2, x0 = xc - kN / 2;
  const std::int64_t xa = std::max<std::int64_t>(x0, 0), xb = std::min<std::int64_t>(x0 + kN, image.nx());
  for (int a = 0; a < kN; ++a) {
    double* row = out + static_cast<std::size_t>(a) * kN;
    const std::int64_t y = y0 + a;
    if (y < 0 || y >= image.ny() || xa >= xb) {
      std::fill_n(row, kN, 0.0);
      continue;
    }
    std::fill(row, row + (xa - x0), 0.0);
    std::memcpy(row + (xa - x0), &image(y, xa), sizeof(double) * static_cast<std::size_t>(xb - xa));
    std::fill(row + (xb - x0), row + kN, 0.0);
  }
}

// Adds the kN x kN patch centred on (yc, xc) of `image` to `out` (outside pixels are 0).
void add_patch(const core::ImageD& image, std::int64_t yc, std::int64_t xc, double* out) {
  const std::int64_t y0 = yc - kN / 2, x0 = xc - kN / 2;
  const std::int64_t xa = std::max<std::int64_t>(x0, 0), xb = std::min<std::int64_t>(x0 + kN, image.nx());
  const std::int64_t ya = std::max<std::int64_t>(y0, 0), yb = std::min<std::int64_t>(y0 + kN, image.ny());
  for (std::int64_t y = ya; y < yb; ++y) {
    double* row = out + static_cast<std::size_t>(y - y0) * kN + (xa - x0);
    const double* in = &image(y, xa);
    for (std::int64_t k = 0; k < xb - xa; ++k) row[k] += in[k];
  }
}

std::vector<Complex> make_filter(const HalfPlane& psf_ft, double pixel_scale, double sigma_arcsec, double klim) {
  const HalfPlane deconv = deconvolution_factors(psf_ft, pixel_scale, klim);
  // The smoothing Gaussian exp(-k^2 / (2 (1/sigma_h)^2)), k in rad/arcsec, on the same grid.
  const double sigma = 1.0 / sigma_arcsec;
  const double coeff = 1.0 / (2.0 * sigma * sigma);
  const double dk = 2.0 * std::numbers::pi / kN / pixel_scale;
  const double norm = 1.0 / (static_cast<double>(kN) * kN);  // the c2r normalisation
  std::vector<Complex> filter(deconv.values.size());
  for (int j = 0; j < kN; ++j) {
    const double ky = (j < kN / 2 ? j : j - kN) * dk;
    for (int i = 0; i < deconv.nkx(); ++i) {
      const double kx = i * dk;
      const double gauss = std::exp(-(kx * kx + ky * ky) * coeff);
      filter[static_cast<std::size_t>(j) * deconv.nkx() + i] = deconv(j, i) * gauss * norm;
    }
  }
  return filter;
}

}  // namespace

PatchGrid make_patch_grid(std::int64_t ny, std::int64_t nx) {
  PatchGrid g;
  g.ny = ny;
  g.nx = nx;
  g.rows = patches_along(ny);
  g.cols = patches_along(nx);
  g.pad_y = (static_cast<std::int64_t>(g.rows) * PatchGrid::kStride + PatchGrid::kOverlap - ny) / 2;
  g.pad_x = (static_cast<std::int64_t>(g.cols) * PatchGrid::kStride + PatchGrid::kOverlap - nx) / 2;
  return g;
}

PatchDetector::PatchDetector(const core::ImageD& psf, double pixel_scale, double sigma_arcsec, double klim,
                             bool rotated_noise_filter) {
  const HalfPlane p = psf_transform_at_origin(psf, kN, kN);
  image_filter_ = make_filter(p, pixel_scale, sigma_arcsec, klim);
  if (rotated_noise_filter) noise_filter_ = make_filter(rotate90(p), pixel_scale, sigma_arcsec, klim);
  // A 90-degree-symmetric PSF (the usual case) gives the same filter for the noise image up to
  // rounding; then image + noise can share one transform (S is linear in the patch).
  if (!noise_filter_.empty()) {
    double peak = 0, diff = 0;
    for (std::size_t k = 0; k < image_filter_.size(); ++k) {
      peak = std::max(peak, std::abs(image_filter_[k]));
      diff = std::max(diff, std::abs(image_filter_[k] - noise_filter_[k]));
    }
    shared_filter_ = diff <= kSharedFilterTolerance * peak;
  }
  // Per row, one past the last column where a filter is nonzero (the band is a disc about k = 0).
  constexpr int nkx = kN / 2 + 1;
  band_.assign(kN, 0);
  for (int j = 0; j < kN; ++j)
    for (int i = 0; i < nkx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * nkx + i;
      const bool nonzero = image_filter_[k] != Complex(0.0, 0.0) || (!noise_filter_.empty() && noise_filter_[k] != Complex(0.0, 0.0));
      if (nonzero) band_[j] = i + 1;
    }
}

PatchDetector::Workspace PatchDetector::make_workspace() const {
  const core::Fft2D& fft = core::Fft2D::get(kN, kN);
  return {fft.make_real(), fft.make_half(), noise_filter_.empty() ? core::FftwArray<Complex>() : fft.make_half()};
}

void PatchDetector::smooth(const core::ImageD& image, const core::ImageD* noise, const PatchGrid& grid, int j, int i,
                           Workspace& ws) const {
  const core::Fft2D& fft = core::Fft2D::get(kN, kN);
  const std::int64_t yc = grid.centre_y(j), xc = grid.centre_x(i);
  extract_patch(image, yc, xc, ws.real.data());
  if (noise && shared_filter_) add_patch(*noise, yc, xc, ws.real.data());
  fft.forward(ws.real.data(), ws.image_ft.data());
  // Outside each row's band (k > k_lim) the filters vanish; inside, plain complex arithmetic
  // (the same values as std::complex's operator* for finite numbers, without its NaN branch).
  double* f = reinterpret_cast<double*>(ws.image_ft.data());
  const double* h = reinterpret_cast<const double*>(image_filter_.data());
  constexpr int nkx = kN / 2 + 1;
  const bool separate = noise && !shared_filter_;
  if (separate) {
    if (noise_filter_.empty()) core::fail(core::ErrorCode::kInternal, "PatchDetector built without the noise filter");
    extract_patch(*noise, yc, xc, ws.real.data());
    fft.forward(ws.real.data(), ws.noise_ft.data());
  }
  const double* fn = separate ? reinterpret_cast<const double*>(ws.noise_ft.data()) : nullptr;
  const double* hn = reinterpret_cast<const double*>(noise_filter_.data());
  for (int j = 0; j < kN; ++j) {
    const std::size_t row = static_cast<std::size_t>(j) * nkx * 2;
    const int end = band_[j];
    for (int i = 0; i < end; ++i) {
      const std::size_t k = row + 2 * i;
      const double a = f[k], b = f[k + 1], c = h[k], d = h[k + 1];
      double re = a * c - b * d, im = a * d + b * c;
      if (fn) {
        const double an = fn[k], bn = fn[k + 1], cn = hn[k], dn = hn[k + 1];
        re = re + (an * cn - bn * dn);
        im = im + (an * dn + bn * cn);
      }
      f[k] = re;
      f[k + 1] = im;
    }
    std::fill(f + row + 2 * end, f + row + 2 * nkx, 0.0);
  }
  fft.inverse(ws.image_ft.data(), ws.real.data());
}

void PatchDetector::find_candidates(const PatchGrid& grid, int j, int i, const DetectionCuts& cuts,
                                    const double* s, std::vector<Position>& out) {
  const std::int64_t y_off = grid.centre_y(j) - kN / 2, x_off = grid.centre_x(i) - kN / 2;
  constexpr int lo = PatchGrid::kMargin, hi = kN - PatchGrid::kMargin;
  for (int a = lo; a < hi; ++a) {
    const std::int64_t y = a + y_off;
    if (!(y > cuts.bound && y < grid.ny - cuts.bound)) continue;
    const double* row = s + static_cast<std::size_t>(a) * kN;
    for (int b = lo; b < hi; ++b) {
      const double c = row[b];
      if (!(c > cuts.min_value)) continue;
      const std::int64_t x = b + x_off;
      if (!(x > cuts.bound && x < grid.nx - cuts.bound)) continue;
      // Neighbours in AnaCal's order: (-1, 0), (0, -1), (0, +1), (+1, 0).
      double wdet = 1.0;
      wdet *= smoothstep(c - row[b - kN], cuts.v_min, cuts.omega_v);
      wdet *= smoothstep(c - row[b - 1], cuts.v_min, cuts.omega_v);
      wdet *= smoothstep(c - row[b + 1], cuts.v_min, cuts.omega_v);
      wdet *= smoothstep(c - row[b + kN], cuts.v_min, cuts.omega_v);
      if (wdet > cuts.min_wdet) out.push_back({static_cast<double>(y), static_cast<double>(x)});
    }
  }
}

}  // namespace anacal::fpfs
