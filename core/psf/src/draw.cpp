// GalSim 2.8.4 drawImage for a lone profile: 'auto' = Convolve(profile, Pixel) by FFT; 'no_pixel'
// = real-space sampling for analytic-x profiles. The FFT recipe's steps are draw_recipe.h's; here
// the k image is the profile's kvalue() times the separable pixel sinc and phase, and the inverse
// is a full 2-D FFT.
#include "anacal/psf/draw.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/fft.h"
#include "anacal/core/limits.h"
#include "anacal/psf/draw_recipe.h"

namespace anacal::psf {
namespace {

using core::ErrorCode;
constexpr double kPi = std::numbers::pi;

void validate(const Profile& profile, const DrawOptions& o) {
  std::ostringstream msg;
  if (o.nx < 1 || o.ny < 1) msg << "image size must be at least 1x1, got " << o.nx << "x" << o.ny;
  else if (static_cast<long long>(o.nx) * o.ny > core::kMaxPixels) {
    core::fail(ErrorCode::kResourceExhausted,
               "draw: image of " + std::to_string(o.nx) + "x" + std::to_string(o.ny) + " pixels exceeds the 1e8-pixel limit");
  } else if (!std::isfinite(o.pixel_scale) || o.pixel_scale <= 0) msg << "pixel_scale must be finite and > 0, got " << o.pixel_scale;
  else if (!std::isfinite(o.offset_x) || !std::isfinite(o.offset_y)) msg << "offset must be finite, got (" << o.offset_x << ", " << o.offset_y << ")";
  else {
    const GSParams& g = profile.gsparams();
    if (g.minimum_fft_size < 2 || g.minimum_fft_size % 2 != 0) msg << "gsparams.minimum_fft_size must be even and >= 2, got " << g.minimum_fft_size;
    else if (g.maximum_fft_size < 2) msg << "gsparams.maximum_fft_size must be >= 2, got " << g.maximum_fft_size;
    else if (!(g.maxk_threshold > 0 && g.maxk_threshold < 1)) msg << "gsparams.maxk_threshold must be in (0, 1), got " << g.maxk_threshold;
  }
  if (!msg.str().empty()) core::fail(ErrorCode::kInvalidArgument, "draw: " + msg.str());
}

// How a profile is drawn into one stamp, all in pixel units.
struct Plan {
  bool real_space = false;
  bool with_pixel = false;
  double cx = 0, cy = 0;  // profile centre in 0-based stamp pixel coordinates
  double sx = 0, sy = 0;  // the same relative to the stamp's integer centre (nx/2, ny/2)
  double maxk = 0;        // of what is transformed (profile, times the pixel), rad/pixel
  FftLayout layout;
};

Plan make_plan(const Profile& profile, const DrawOptions& o) {
  validate(profile, o);
  const GSParams& g = profile.gsparams();
  const double s = o.pixel_scale;
  Plan plan;
  plan.with_pixel = o.method == DrawMethod::kAuto;
  plan.real_space = o.method == DrawMethod::kNoPixel && profile.analytic_x();

  // GalSim's integer centre is pixel nx/2 (0-based); the true centre is (nx-1)/2, and drawImage
  // shifts the profile by (true centre - integer centre) + offset.
  const int ix = o.nx / 2, iy = o.ny / 2;
  const double base_x = o.centre == StampCentre::kIndex ? ix : 0.5 * (o.nx - 1);
  const double base_y = o.centre == StampCentre::kIndex ? iy : 0.5 * (o.ny - 1);
  plan.cx = base_x + o.offset_x;
  plan.cy = base_y + o.offset_y;
  plan.sx = plan.cx - ix;
  plan.sy = plan.cy - iy;

  const double stepk = profile.stepk() * s;  // rad/pixel
  const double maxk = profile.maxk() * s;
  if (!(stepk > 0) || !(maxk > 0)) core::fail(ErrorCode::kInternal, "draw: " + profile.describe() + " has no positive stepk/maxk");
  const DrawnScales scales = drawn_scales(stepk, maxk, std::hypot(plan.sx, plan.sy), plan.with_pixel, g);
  plan.maxk = scales.maxk;
  plan.layout.good_image_size = good_image_size(scales.stepk / s, s);
  if (plan.real_space) return plan;

  // Big enough for the target stamp, recentred so its integer centre is at 0.
  const long long n = std::max<long long>(good_image_size(scales.shifted_stepk / s, s), recentred_size(o.nx, o.ny, ix, iy));
  const FftGrid grid = fft_grid(n, scales.maxk, true, g, "draw", profile, o.nx, o.ny, "; use a larger maximum or a smaller image");
  plan.layout.fft_size = grid.n;
  plan.layout.k_size = grid.nk;
  return plan;
}

core::ImageD draw_real_space(const Profile& profile, const DrawOptions& o, const Plan& plan) {
  const double s = o.pixel_scale;
  core::ImageD image(o.nx, o.ny);
  for (int j = 0; j < o.ny; ++j) {
    const double y = (j - plan.cy) * s;
    for (int i = 0; i < o.nx; ++i) image(j, i) = profile.xvalue((i - plan.cx) * s, y) * s * s;
  }
  return image;
}

core::ImageD draw_fft(const Profile& profile, const DrawOptions& o, const Plan& plan) {
  const int n = plan.layout.fft_size;
  const int half_nk = plan.layout.k_size / 2;
  const double s = o.pixel_scale;
  const double dk = 2.0 * kPi / n;
  const core::Fft2D& fft = core::Fft2D::get(n, n);
  auto half = fft.make_half();  // zero-filled

  // Separable factors: the centring phase e^{-i k.x0} and the pixel's sinc in each axis.
  const int nk_rows = 2 * half_nk + 1;
  std::vector<std::complex<double>> fx(half_nk + 1), fy(nk_rows);
  for (int p = 0; p <= half_nk; ++p) {
    const double k = p * dk;
    fx[p] = std::polar(plan.with_pixel ? pixel_sinc(k / (2 * kPi)) : 1.0, -k * plan.sx);
  }
  for (int p = -half_nk; p <= half_nk; ++p) {
    const double k = p * dk;
    fy[p + half_nk] = std::polar(plan.with_pixel ? pixel_sinc(k / (2 * kPi)) : 1.0, -k * plan.sy);
  }

  // The k plane kx, ky in [-Nk/2, Nk/2] (both Nyquist rows and columns included, as GalSim's
  // wrap does), a row at a time, folded onto the stored half plane.
  std::vector<double> re(half_nk + 1), im(half_nk + 1);
  double* half_plane = reinterpret_cast<double*>(half.data());  // interleaved re, im
  for (int py = -half_nk; py <= half_nk; ++py) {
    const double ky = py * dk / s;
    const std::complex<double> phase_y = fy[py + half_nk];
    for (int px = 0; px <= half_nk; ++px) {
      const std::complex<double> v = profile.kvalue(px * dk / s, ky) * fx[px] * phase_y;
      re[px] = v.real();
      im[px] = v.imag();
    }
    fold_k_row(py, half_nk, re.data(), im.data(), half_plane, n);
  }

  auto real = fft.make_real();
  fft.inverse(half.data(), real.data());

  // Real-space index (x mod N, y mod N) holds the pixel at x, y from the stamp's integer centre.
  const double norm = 1.0 / (static_cast<double>(n) * n);
  core::ImageD image(o.nx, o.ny);
  const int ix = o.nx / 2, iy = o.ny / 2;
  for (int j = 0; j < o.ny; ++j) {
    const double* row = real.data() + static_cast<std::size_t>(wrap_index(j - iy, n)) * n;
    copy_wrapped_row(row, n, ix, o.nx, norm, image.data() + static_cast<std::size_t>(j) * o.nx, false);
  }
  return image;
}

}  // namespace

int good_fft_size(int n) {
  if (n <= 2) return 2;
  // GalSim's formula, including its 1e-5 reduction against rounding.
  const double insize = (1.0 - 1e-5) * n;
  const double log2n = std::log(2.0) * std::ceil(std::log(insize) / std::log(2.0));
  double log2n3 = std::log(3.0) + std::log(2.0) * std::ceil((std::log(insize) - std::log(3.0)) / std::log(2.0));
  log2n3 = std::max(log2n3, std::log(6.0));  // must be even
  return static_cast<int>(std::ceil(std::exp(std::min(log2n, log2n3)) - 1e-5));
}

int good_image_size(double stepk, double pixel_scale) {
  if (!std::isfinite(stepk) || stepk <= 0 || !std::isfinite(pixel_scale) || pixel_scale <= 0) {
    std::ostringstream msg;
    msg << "good_image_size: stepk and pixel_scale must be finite and > 0, got " << stepk << ", " << pixel_scale;
    core::fail(ErrorCode::kInvalidArgument, msg.str());
  }
  const double nd = 2.0 * kPi / (pixel_scale * stepk);
  if (nd > static_cast<double>(INT_MAX / 2)) {
    core::fail(ErrorCode::kResourceExhausted, "good_image_size: stepk " + std::to_string(stepk) + " needs an image beyond 2^30 pixels");
  }
  // GalSim's slop keeps round-off from adding pixels; then round up to even.
  const int size = static_cast<int>(std::ceil(nd * (1.0 - 1e-12)));
  return 2 * ((size + 1) / 2);
}

FftLayout fft_layout(const Profile& profile, const DrawOptions& options) { return make_plan(profile, options).layout; }

core::ImageD draw(const Profile& profile, const DrawOptions& options) {
  const Plan plan = make_plan(profile, options);
  return plan.real_space ? draw_real_space(profile, options, plan) : draw_fft(profile, options, plan);
}

}  // namespace anacal::psf
