#include "anacal/fpfs/kernels.h"

#include <cmath>
#include <numbers>

namespace anacal::fpfs {
namespace {

double factorial(int n) {
  double f = 1;
  for (int k = 2; k <= n; ++k) f *= k;
  return f;
}

// Associated Laguerre polynomial L_c^m(u) by the three-term recursion.
double laguerre(int c, int m, double u) {
  double prev = 1.0;
  if (c == 0) return prev;
  double cur = 1.0 + m - u;
  for (int k = 2; k <= c; ++k) {
    const double next = (2.0 + (m - 1.0 - u) / k) * cur - (1.0 + (m - 1.0) / k) * prev;
    prev = cur;
    cur = next;
  }
  return cur;
}

// chi_nm(k) * N^2 without the truncation: (-1)^d sqrt(c!/d!) L_c^m(u) u^{m/2} e^{i m phi} i^n G,
// using u^{m/2} e^{i m phi} = ((kx + i ky) / sigma)^m.
Complex shapelet(int n, int m, double kx, double ky, double sigma, double gauss) {
  const int c = (n - m) / 2, d = (n + m) / 2;
  const double coeff = (d % 2 == 0 ? 1.0 : -1.0) * std::sqrt(factorial(c) / factorial(d));
  const double u = (kx * kx + ky * ky) / (sigma * sigma);
  const Complex z(kx / sigma, ky / sigma);
  Complex zm(1.0, 0.0);
  for (int k = 0; k < m; ++k) zm *= z;
  static const Complex ipow[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  return coeff * laguerre(c, m, u) * gauss * zm * ipow[n % 4];
}

struct ShapeletPick {
  int n, m;
  bool imag;
};
// m00, m20, m22c, m22s, m40, m42c, m42s, m44c, m44s, m60, m64c, m64s.
constexpr ShapeletPick kPicks[kNumShapeletModes] = {{0, 0, false}, {2, 0, false}, {2, 2, false}, {2, 2, true},
                                                     {4, 0, false}, {4, 2, false}, {4, 2, true},  {4, 4, false},
                                                     {4, 4, true},  {6, 0, false}, {6, 4, false}, {6, 4, true}};

}  // namespace

KernelBank make_kernels(int npix, double pixel_scale, double sigma_arcsec, const Kmax& kmax, bool detection_modes) {
  KernelBank bank;
  bank.npix = npix;
  bank.pixel_scale = pixel_scale;
  bank.sigma_arcsec = sigma_arcsec;
  bank.kmax = kmax;
  const int nmodes = detection_modes ? kNumModes : kNumShapeletModes;
  bank.kernels.assign(nmodes, HalfPlane(npix, npix));

  const double sigma = pixel_scale / sigma_arcsec;  // Gaussian width in k, rad/pixel
  const double sigma2 = sigma * sigma;
  const double factor = 2.0 * std::numbers::pi / npix;
  const double kmax2 = kmax.kmax * kmax.kmax;
  const double norm = static_cast<double>(npix) * static_cast<double>(npix);
  // Neighbour offsets (x_i, y_i): +x, +y, -x, -y.
  constexpr int off_x[4] = {1, 0, -1, 0};
  constexpr int off_y[4] = {0, 1, 0, -1};

  for (int j = 0; j < npix; ++j) {
    const double ky = factor * (j <= npix / 2 ? j : j - npix);
    for (int i = 0; i <= npix / 2; ++i) {
      const double kx = factor * i;
      const double r2 = kx * kx + ky * ky;
      if (!(r2 <= kmax2)) continue;  // truncated: all kernels stay 0
      const double gauss = std::exp(-r2 / (2.0 * sigma2));
      for (int p = 0; p < kNumShapeletModes; ++p) {
        const Complex chi = shapelet(kPicks[p].n, kPicks[p].m, kx, ky, sigma, gauss) / norm;
        bank.kernels[p](j, i) = kPicks[p].imag ? chi.imag() : chi.real();
      }
      if (!detection_modes) continue;
      const double g = gauss / norm;
      const double q1 = (kx * kx - ky * ky) / sigma2 * g;
      const double q2 = (2.0 * kx * ky) / sigma2 * g;
      const Complex d1(0.0, -kx * g), d2(0.0, -ky * g);
      for (int r = 0; r < 4; ++r) {
        const Complex shift = std::polar(1.0, kx * off_x[r] + ky * off_y[r]);
        bank.kernels[kV0 + r](j, i) = g * (1.0 - shift);
        bank.kernels[kDV0Dg1 + r](j, i) = q1 - (q1 + static_cast<double>(off_x[r]) * d1 - static_cast<double>(off_y[r]) * d2) * shift;
        bank.kernels[kDV0Dg2 + r](j, i) = q2 - (q2 + static_cast<double>(off_y[r]) * d1 + static_cast<double>(off_x[r]) * d2) * shift;
      }
    }
  }
  return bank;
}

}  // namespace anacal::fpfs
