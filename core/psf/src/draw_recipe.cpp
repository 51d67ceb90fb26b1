#include "anacal/psf/draw_recipe.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/psf/draw.h"

namespace anacal::psf {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

double pixel_sinc(double u) {
  if (std::abs(u) < 1e-4) return 1.0 - (kPi * kPi / 6.0) * u * u;
  return std::sin(kPi * u) / (kPi * u);
}

double convolved_stepk(double stepk_a, double stepk_b) {
  return std::pow(1.0 / (stepk_a * stepk_a) + 1.0 / (stepk_b * stepk_b), -0.5);
}

DrawnScales drawn_scales(double stepk, double maxk, double shift, bool with_pixel, const GSParams& gsparams) {
  DrawnScales scales{stepk, stepk, maxk};
  if (shift != 0.0) scales.shifted_stepk = kPi / (kPi / stepk + shift);
  if (with_pixel) {  // the unit pixel: stepk pi, maxk 2/maxk_threshold
    scales.stepk = convolved_stepk(scales.stepk, kPi);
    scales.shifted_stepk = convolved_stepk(scales.shifted_stepk, kPi);
    scales.maxk = std::min(maxk, 2.0 / gsparams.maxk_threshold);
  }
  return scales;
}

long long recentred_size(int nx, int ny, int ix, int iy) {
  return std::max<long long>(
      {2LL * std::max({ix, nx - 1 - ix, iy, ny - 1 - iy}), static_cast<long long>(nx), static_cast<long long>(ny)});
}

FftGrid fft_grid(long long min_size, double maxk, bool fold, const GSParams& g, std::string_view who,
                 const Profile& profile, int nx, int ny, std::string_view hint) {
  const auto too_large = [&](long long size) {
    std::ostringstream msg;
    msg << who << ": FFT size " << size << " exceeds gsparams.maximum_fft_size = " << g.maximum_fft_size << " for "
        << profile.describe() << " on a " << nx << "x" << ny << " stamp" << hint;
    core::fail(core::ErrorCode::kResourceExhausted, msg.str());
  };
  if (min_size > g.maximum_fft_size) too_large(min_size);
  FftGrid grid;
  grid.n = std::max(good_fft_size(static_cast<int>(min_size)), g.minimum_fft_size);
  const double dk = 2.0 * kPi / grid.n;
  long long nk = grid.n;
  if (fold && !(static_cast<double>(grid.n) * dk / 2.0 > maxk)) nk = 2 * static_cast<long long>(std::ceil(maxk / dk));
  if (nk > g.maximum_fft_size) too_large(nk);
  grid.nk = static_cast<int>(nk);
  return grid;
}

void fold_k_row(int py, int half_nk, const double* re, const double* im, double* half, int n) {
  const auto nkx = static_cast<std::size_t>(n / 2 + 1);
  const auto row = static_cast<std::size_t>(wrap_index(py, n)), partner_row = static_cast<std::size_t>(wrap_index(-py, n));
  for (int px = 0; px <= half_nk; ++px) {
    int mx = wrap_index(px, n);
    if (mx <= n / 2) {  // else represented by its Hermitian partner
      double* d = half + 2 * (row * nkx + static_cast<std::size_t>(mx));
      d[0] += re[px];
      d[1] += im[px];
    }
    if (px > 0) {
      mx = wrap_index(-px, n);
      if (mx <= n / 2) {
        double* d = half + 2 * (partner_row * nkx + static_cast<std::size_t>(mx));
        d[0] += re[px];
        d[1] -= im[px];
      }
    }
  }
}

}  // namespace anacal::psf
