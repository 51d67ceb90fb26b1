// GalSim 2.8.4 drawImage for a lone profile: 'auto' = Convolve(profile, Pixel) by FFT; 'no_pixel'
// = real-space sampling for analytic-x profiles. Everything below works in pixel units (k in
// rad/pixel) as GalSim does after converting the profile to image coordinates.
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

namespace anacal::psf {
namespace {

using core::ErrorCode;
constexpr double kPi = std::numbers::pi;

// sin(pi u)/(pi u), with GalSim's series below 1e-4.
double sinc(double u) {
  if (std::abs(u) < 1e-4) return 1.0 - (kPi * kPi / 6.0) * u * u;
  return std::sin(kPi * u) / (kPi * u);
}

int positive_mod(long long a, int n) {
  const long long r = a % n;
  return static_cast<int>(r < 0 ? r + n : r);
}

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

// Convolution rule: stepk = (sum stepk_i^-2)^-1/2.
double convolved_stepk(double a, double b) { return 1.0 / std::sqrt(1.0 / (a * a) + 1.0 / (b * b)); }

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

  double stepk = profile.stepk() * s;  // rad/pixel
  double maxk = profile.maxk() * s;
  if (!(stepk > 0) || !(maxk > 0)) core::fail(ErrorCode::kInternal, "draw: " + profile.describe() + " has no positive stepk/maxk");
  // A shift by d enlarges the radius to enclose: stepk -> pi / (pi/stepk + |d|) (GalSim Transform).
  double shifted_stepk = stepk;
  const double shift = std::hypot(plan.sx, plan.sy);
  if (shift != 0.0) shifted_stepk = kPi / (kPi / stepk + shift);
  if (plan.with_pixel) {
    const double pixel_stepk = kPi, pixel_maxk = 2.0 / g.maxk_threshold;  // unit pixel
    stepk = convolved_stepk(stepk, pixel_stepk);
    shifted_stepk = convolved_stepk(shifted_stepk, pixel_stepk);
    maxk = std::min(maxk, pixel_maxk);
  }
  plan.maxk = maxk;
  plan.layout.good_image_size = good_image_size(stepk / s, s);
  if (plan.real_space) return plan;

  long long n = good_image_size(shifted_stepk / s, s);
  // Big enough for the target stamp, recentred so its integer centre is at 0.
  const long long image_n = std::max<long long>({2LL * std::max(ix, iy), o.nx, o.ny});
  n = std::max(n, image_n);
  const auto too_large = [&](long long size) {
    std::ostringstream msg;
    msg << "draw: FFT size " << size << " exceeds gsparams.maximum_fft_size = " << g.maximum_fft_size << " for "
        << profile.describe() << " on a " << o.nx << "x" << o.ny << " stamp; use a larger maximum or a smaller image";
    core::fail(ErrorCode::kResourceExhausted, msg.str());
  };
  if (n > g.maximum_fft_size) too_large(n);
  n = std::max(good_fft_size(static_cast<int>(n)), g.minimum_fft_size);
  const double dk = 2.0 * kPi / static_cast<double>(n);
  long long nk = n;
  // If the k grid of this N does not reach maxk, draw a larger one and fold it (aliasing).
  if (!(static_cast<double>(n) * dk / 2.0 > maxk)) nk = 2 * static_cast<long long>(std::ceil(maxk / dk));
  if (nk > g.maximum_fft_size) too_large(nk);
  plan.layout.fft_size = static_cast<int>(n);
  plan.layout.k_size = static_cast<int>(nk);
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
  const int nkx = fft.nkx();
  auto half = fft.make_half();  // zero-filled

  // Separable factors: the centring phase e^{-i k.x0} and the pixel's sinc in each axis.
  const int nk_rows = 2 * half_nk + 1;
  std::vector<std::complex<double>> fx(half_nk + 1), fy(nk_rows);
  for (int p = 0; p <= half_nk; ++p) {
    const double k = p * dk;
    fx[p] = std::polar(plan.with_pixel ? sinc(k / (2 * kPi)) : 1.0, -k * plan.sx);
  }
  for (int p = -half_nk; p <= half_nk; ++p) {
    const double k = p * dk;
    fy[p + half_nk] = std::polar(plan.with_pixel ? sinc(k / (2 * kPi)) : 1.0, -k * plan.sy);
  }

  // The k plane kx, ky in [-Nk/2, Nk/2] (both Nyquist rows and columns included, as GalSim's
  // wrap does) folded modulo N onto the stored half plane kx = 0..N/2. Negative kx come from
  // Hermitian symmetry F(-k) = conj F(k).
  const auto add = [&](long long qx, long long qy, std::complex<double> v) {
    const int mx = positive_mod(qx, n);
    if (mx > n / 2) return;  // represented by its Hermitian partner
    half[static_cast<std::size_t>(positive_mod(qy, n)) * nkx + mx] += v;
  };
  for (int py = -half_nk; py <= half_nk; ++py) {
    const double ky = py * dk / s;
    const std::complex<double> phase_y = fy[py + half_nk];
    for (int px = 0; px <= half_nk; ++px) {
      const std::complex<double> v = profile.kvalue(px * dk / s, ky) * fx[px] * phase_y;
      add(px, py, v);
      if (px > 0) add(-px, -py, std::conj(v));
    }
  }

  auto real = fft.make_real();
  fft.inverse(half.data(), real.data());

  // Real-space index (x mod N, y mod N) holds the pixel at x, y from the stamp's integer centre.
  const double norm = 1.0 / (static_cast<double>(n) * n);
  core::ImageD image(o.nx, o.ny);
  const int ix = o.nx / 2, iy = o.ny / 2;
  for (int j = 0; j < o.ny; ++j) {
    const double* row = real.data() + static_cast<std::size_t>(positive_mod(j - iy, n)) * n;
    for (int i = 0; i < o.nx; ++i) image(j, i) = row[positive_mod(i - ix, n)] * norm;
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
