#include "anacal/fpfs/psf_fourier.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"
#include "anacal/core/fft.h"

namespace anacal::fpfs {
namespace {

HalfPlane transform(const core::FftwArray<double>& real, int ny, int nx) {
  const core::Fft2D& fft = core::Fft2D::get(ny, nx);
  core::FftwArray<Complex> half = fft.make_half();
  fft.forward(real.data(), half.data());
  HalfPlane out(ny, nx);
  for (std::size_t k = 0; k < out.values.size(); ++k) out.values[k] = half[k];
  return out;
}

int wrap(int i, int n) { return ((i % n) + n) % n; }

}  // namespace

HalfPlane psf_transform(const core::ImageD& psf) {
  const int ny = static_cast<int>(psf.ny()), nx = static_cast<int>(psf.nx());
  core::FftwArray<double> real(psf.size());
  for (std::size_t k = 0; k < psf.size(); ++k) real[k] = psf.values()[k];
  return transform(real, ny, nx);
}

HalfPlane psf_transform_at_origin(const core::ImageD& psf, int ny, int nx) {
  const int py = static_cast<int>(psf.ny()), px = static_cast<int>(psf.nx());
  if (py > ny || px > nx) {
    core::fail(core::ErrorCode::kInvalidArgument, "PSF image " + std::to_string(px) + "x" + std::to_string(py) +
                                                      " does not fit the " + std::to_string(nx) + "x" +
                                                      std::to_string(ny) + " detection patch");
  }
  core::FftwArray<double> real(static_cast<std::size_t>(ny) * nx);
  for (int j = 0; j < py; ++j)
    for (int i = 0; i < px; ++i)
      real[static_cast<std::size_t>(wrap(j - py / 2, ny)) * nx + wrap(i - px / 2, nx)] = psf(j, i);
  return transform(real, ny, nx);
}

HalfPlane rotate90(const HalfPlane& f) {
  if (f.ny != f.nx) core::fail(core::ErrorCode::kInvalidArgument, "rotate90 needs a square grid");
  const int n = f.ny;
  // Value of the full (Hermitian-completed) transform at row r, column c.
  auto full = [&](int r, int c) {
    r = wrap(r, n);
    c = wrap(c, n);
    if (c <= n / 2) return f(r, c);
    return std::conj(f(wrap(-r, n), n - c));
  };
  HalfPlane out(n, n);
  // out at (kx = i, ky = j) is F at (kx' = j, ky' = -i).
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < out.nkx(); ++i) out(j, i) = full(-i, j);
  return out;
}

HalfPlane power_spectrum(const HalfPlane& f) {
  HalfPlane out(f.ny, f.nx);
  for (std::size_t k = 0; k < f.values.size(); ++k) {
    const double a = std::abs(f.values[k]);
    out.values[k] = a * a;
  }
  return out;
}

Kmax find_kmax(const HalfPlane& psf_power, double pixel_scale, double sigma_arcsec, double threshold) {
  const int n = psf_power.ny;
  const double dk = 2.0 * std::numbers::pi / n;
  // exp(-r2 / (2 sigma^2)) with 2 sigma^2 = (s / sigma_h)^2: the squared Gaussian kernel.
  const double sigma = (pixel_scale / sigma_arcsec) / std::sqrt(2.0);
  const double pi2 = std::numbers::pi * std::numbers::pi;
  double min_r = std::numeric_limits<double>::max();
  bool crossed = false;
  for (int j = 0; j < n; ++j) {
    const double ky = dk * (j <= n / 2 ? j : j - n);
    for (int i = 0; i < psf_power.nkx(); ++i) {
      const double kx = dk * i;
      const double r2 = kx * kx + ky * ky;
      if (r2 > pi2) continue;
      const double p = psf_power(j, i).real();
      const double ratio = p == 0 ? std::numeric_limits<double>::infinity() : std::exp(-r2 / (2.0 * sigma * sigma)) / p;
      if (ratio < threshold) {
        min_r = std::min(min_r, std::sqrt(r2));
        crossed = true;
      }
    }
  }
  Kmax out;
  out.crossed = crossed;
  if (!crossed) {
    out.steps = n / 2 - 1;
  } else {
    out.raw_steps = min_r / dk;
    const int steps = static_cast<int>(std::round(out.raw_steps));
    out.steps = std::min(std::max(steps, n / 5), n / 2 - 1);
  }
  // The same expressions as AnaCal: the kernel cut compares with kmax^2 in rad/pixel and the
  // deconvolution cut with klim^2 in rad/arcsec; on lattice points at exactly `steps` they round
  // differently, and both must be reproduced.
  out.kmax = out.steps * (2.0 * std::numbers::pi / n);
  out.klim = out.kmax / pixel_scale;
  return out;
}

HalfPlane deconvolution_factors(const HalfPlane& p, double pixel_scale, double klim) {
  const Complex p0 = p(0, 0);
  if (!(std::abs(p0.imag()) <= kMaxImagP0) || !(p0.real() > 0)) {
    std::ostringstream msg;
    msg << "PSF transform at k = 0 must be real and positive (|Im| <= " << kMaxImagP0 << "), got " << core::format_shortest(p0.real())
        << (p0.imag() < 0 ? " - " : " + ") << core::format_shortest(std::abs(p0.imag())) << "i";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  const double floor = kMinDeconvRatio * p0.real();
  const double dky = 2.0 * std::numbers::pi / p.ny / pixel_scale;
  const double dkx = 2.0 * std::numbers::pi / p.nx / pixel_scale;
  const double klim2 = klim * klim;
  HalfPlane out(p.ny, p.nx);
  for (int j = 0; j < p.ny; ++j) {
    const double ky = (j < p.ny / 2 ? j : j - p.ny) * dky;
    for (int i = 0; i < p.nkx(); ++i) {
      const double kx = i * dkx;
      if (kx * kx + ky * ky > klim2) continue;  // stays 0
      const Complex v = p(j, i);
      out(j, i) = std::abs(v) < floor ? Complex(1.0 / floor, 0.0) : 1.0 / v;
    }
  }
  return out;
}

}  // namespace anacal::fpfs
