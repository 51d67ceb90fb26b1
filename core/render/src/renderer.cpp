// GalSim 2.8.4 drawImage for galaxy (x) PSF, in pixel units after GalSim's conversion to image
// coordinates (k in rad/pixel), by the recipe of psf/draw_recipe.h (sizes, folding, wrapping the
// stamp off the periodic grid), shared with psf::draw. What is particular here is speed: the PSF
// (x pixel) k table is cached per FFT size, the galaxy is evaluated a row at a time, an unfolded
// grid is written without clearing, and the inverse FFT computes only the stamp's rows
// (band_fft.h); tests pin the two to each other.
#include "anacal/render/renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <thread>
#include <utility>

#include "anacal/core/error.h"
#include "anacal/core/fft.h"
#include "anacal/core/threads.h"
#include "anacal/psf/draw_recipe.h"
#include "anacal/psf/psf_image.h"
#include "band_fft.h"

namespace anacal::render {
namespace {

using core::ErrorCode;
using cplx = std::complex<double>;
constexpr double kPi = std::numbers::pi;

// Per-thread FFT buffers, one set per FFT size.
struct Scratch {
  core::FftwArray<cplx> half, row_in;
  core::FftwArray<double> row_out;
  std::vector<double> row, vre, vim, fxr, fxi, partner_re, partner_im;
  std::vector<cplx> crow, fy;
  std::vector<char> written;
};

Scratch& scratch_for(const detail::BandInverse& fft, int nk) {
  thread_local std::map<int, Scratch> buffers;
  Scratch& s = buffers[fft.n()];
  const auto n = static_cast<std::size_t>(fft.n()), nkx = static_cast<std::size_t>(fft.nkx());
  if (s.half.size() != n * nkx) {
    s.half = core::FftwArray<cplx>(n * nkx);
    s.row_in = core::FftwArray<cplx>(nkx);
    s.row_out = core::FftwArray<double>(n);
  }
  const auto cols = static_cast<std::size_t>(nk / 2 + 1);
  for (auto* v : {&s.row, &s.vre, &s.vim, &s.fxr, &s.fxi}) v->resize(cols);
  s.crow.resize(cols);
  s.fy.resize(static_cast<std::size_t>(nk + 1));
  s.partner_re.resize(n);
  s.partner_im.resize(n);
  s.written.resize(n);
  return s;
}

}  // namespace

// PSF (x pixel) on the k grid px = 0..nk/2, py = -nk/2..nk/2 (row py + nk/2).
struct Renderer::KTable {
  int n = 0, nk = 0;
  bool real = true;
  std::vector<double> re, im;
};

struct Renderer::PsfSource {
  std::shared_ptr<const psf::Profile> analytic;  // null for an image PSF
  core::ImageD image;                            // sum 1, centre (N/2, N/2)
  double stepk = 0, maxk = 0;                    // rad/arcsec
  std::string description;
  // For FftRule::kCompact (analytic-x PSFs only): the unit-flux PSF's central surface brightness
  // times pixel area (an upper bound of any stamp's peak per unit flux) and its FWHM in pixels.
  bool compact_ok = false;
  double peak_per_flux = 0, fwhm_pixels = 0;
};

struct Renderer::Cache {
  std::mutex mutex;
  std::map<std::pair<int, int>, std::shared_ptr<const KTable>> tables;
};

Renderer::Renderer(std::shared_ptr<const psf::Profile> psf, RenderSettings settings)
    : settings_(settings), cache_(std::make_shared<Cache>()) {
  if (!psf) core::fail(ErrorCode::kInvalidArgument, "Renderer: null PSF");
  if (!std::isfinite(settings.pixel_scale) || !(settings.pixel_scale > 0)) {
    core::fail(ErrorCode::kInvalidArgument, "Renderer: pixel scale must be finite and > 0, got " + std::to_string(settings.pixel_scale));
  }
  gsparams_ = psf->gsparams();
  auto src = std::make_shared<PsfSource>();
  src->stepk = psf->stepk();
  src->maxk = psf->maxk();
  src->description = psf->describe();
  if (psf->analytic_x()) {
    const double s = settings.pixel_scale, p0 = psf->xvalue(0, 0);
    if (std::isfinite(p0) && p0 > 0) {
      // FWHM from the profile along +x (round PSFs; an elliptical one is covered by the safety
      // factor of folding_estimate): bisection for P(r) = P(0)/2 in [0, 50 px].
      double lo = 0, hi = 50;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (psf->xvalue(mid * s, 0) > 0.5 * p0 ? lo : hi) = mid;
      }
      src->peak_per_flux = p0 * s * s / psf->flux();
      src->fwhm_pixels = 2 * hi;
      src->compact_ok = true;
    }
  }
  src->analytic = std::move(psf);
  psf_ = std::move(src);
}

const char* fft_rule_name(FftRule rule) { return rule == FftRule::kCompact ? "compact" : "galsim"; }

FftRule parse_fft_rule(const std::string& name) {
  if (name == "galsim") return FftRule::kGalSim;
  if (name == "compact") return FftRule::kCompact;
  core::fail(ErrorCode::kInvalidArgument, "render FFT rule must be galsim or compact, got '" + name + "'");
}

Renderer::Renderer(std::shared_ptr<const PsfSource> psf, RenderSettings settings, const GSParams& gsparams)
    : psf_(std::move(psf)), settings_(settings), gsparams_(gsparams), cache_(std::make_shared<Cache>()) {}

Renderer Renderer::with_psf_image(const core::ImageD& psf_image, RenderSettings settings, const GSParams& gsparams) {
  if (settings.method != psf::DrawMethod::kAuto) {
    core::fail(ErrorCode::kInvalidArgument,
               "a PSF image already contains the pixel response: draw with method auto, not no_pixel");
  }
  if (!std::isfinite(settings.pixel_scale) || !(settings.pixel_scale > 0)) {
    core::fail(ErrorCode::kInvalidArgument, "Renderer: pixel scale must be finite and > 0");
  }
  int size = static_cast<int>(std::max(psf_image.nx(), psf_image.ny()));
  size += size % 2;
  auto src = std::make_shared<PsfSource>();
  src->image = psf::prepare_psf_image(psf_image, size).image;
  // Radius enclosing 1 - folding_threshold of |flux| about the centre pixel, plus half a pixel.
  const int c = size / 2;
  std::vector<std::pair<double, double>> by_radius;
  double total = 0;
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const double v = std::abs(src->image(j, i));
      by_radius.emplace_back(std::hypot(i - c, j - c), v);
      total += v;
    }
  std::sort(by_radius.begin(), by_radius.end());
  double enclosed = 0, radius = 0;
  for (const auto& [r, v] : by_radius) {
    enclosed += v;
    radius = r;
    if (enclosed >= (1.0 - gsparams.folding_threshold) * total) break;
  }
  src->stepk = kPi / ((radius + 0.5) * settings.pixel_scale);
  src->maxk = kPi / settings.pixel_scale;
  std::ostringstream d;
  d << "image " << size << "x" << size << " (unit sum, centre " << c << "," << c << ")";
  src->description = d.str();
  return Renderer(std::move(src), settings, gsparams);
}

std::string Renderer::psf_description() const { return psf_->description; }
double Renderer::psf_stepk() const { return psf_->stepk; }
double Renderer::psf_maxk() const { return psf_->maxk; }

StampLayout Renderer::layout(const KProfile& galaxy, int nx, int ny, int ix, int iy, double sx, double sy) const {
  const GSParams& g = gsparams_;
  const double s = settings_.pixel_scale;
  const bool image_psf = !psf_->analytic;
  const bool with_pixel = settings_.method == psf::DrawMethod::kAuto && !image_psf;
  if (!std::isfinite(sx) || !std::isfinite(sy)) core::fail(ErrorCode::kInvalidArgument, "Renderer: non-finite galaxy position");
  // Convolve(galaxy, PSF) in arcsec, then Transform by 1/scale (stepk/major, maxk/minor, both
  // 1/scale), the shift, and the unit pixel.
  const double stepk = psf::convolved_stepk(galaxy.stepk(), psf_->stepk) / (1.0 / s);
  const double maxk = std::min(galaxy.maxk(), psf_->maxk) / (1.0 / s);
  if (!(stepk > 0) || !(maxk > 0)) core::fail(ErrorCode::kInternal, "Renderer: " + galaxy.describe() + " has no positive stepk/maxk");
  const psf::DrawnScales scales = psf::drawn_scales(stepk, maxk, std::hypot(sx, sy), with_pixel, g);
  StampLayout l;
  l.good_size = psf::good_image_size(scales.shifted_stepk, 1.0);
  if (nx <= 0) nx = ny = l.good_size;  // automatic stamp
  if (ix < 0) {
    ix = nx / 2;
    iy = ny / 2;
  }
  l.nx = nx;
  l.ny = ny;
  l.ix = ix;
  l.iy = iy;
  l.sx = sx;
  l.sy = sy;
  // Big enough for the stamp recentred on its integer centre.
  const long long n0 = std::max<long long>(l.good_size, psf::recentred_size(nx, ny, ix, iy));
  const psf::FftGrid grid = psf::fft_grid(n0, scales.maxk, !image_psf, g, "render", galaxy, nx, ny);
  l.fft_size = grid.n;
  l.k_size = grid.nk;
  return l;
}

StampLayout Renderer::auto_layout(const KProfile& galaxy, double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) core::fail(ErrorCode::kInvalidArgument, "Renderer: non-finite galaxy position");
  const double cx = std::ceil(x), cy = std::ceil(y);
  StampLayout l = layout(galaxy, 0, 0, -1, -1, x - cx, y - cy);
  l.x0 = static_cast<std::int64_t>(cx) - l.nx / 2;
  l.y0 = static_cast<std::int64_t>(cy) - l.ny / 2;
  return l;
}

StampLayout Renderer::full_layout(const KProfile& galaxy, double x, double y, int nx, int ny) const {
  if (nx < 1 || ny < 1) core::fail(ErrorCode::kInvalidArgument, "Renderer: image must be at least 1x1");
  StampLayout l = layout(galaxy, nx, ny, nx / 2, ny / 2, x - nx / 2, y - ny / 2);
  l.x0 = l.y0 = 0;
  return l;
}

Stamp Renderer::draw_stamp(const KProfile& galaxy, double x, double y) const {
  const StampLayout l = auto_layout(galaxy, x, y);
  Stamp stamp;
  stamp.x0 = l.x0;
  stamp.y0 = l.y0;
  stamp.image = core::ImageD(l.nx, l.ny);
  stamp.fft_size = draw_auto_into(galaxy, l, stamp.image.data());
  return stamp;
}

int Renderer::draw_auto_into(const KProfile& galaxy, const StampLayout& l, double* out) const {
  if (settings_.fft_rule == FftRule::kCompact) {
    if (const int n = draw_compact(galaxy, l, out)) return n;
  }
  draw(galaxy, l, out, l.nx, false);  // writes every pixel
  return l.fft_size;
}

Stamp Renderer::draw_stamp_on(const KProfile& galaxy, double x, double y, int n) const {
  StampLayout l = auto_layout(galaxy, x, y);
  if (n % 2 != 0 || n < psf::recentred_size(l.nx, l.ny, l.ix, l.iy) || l.k_size != l.fft_size)
    core::fail(ErrorCode::kInvalidArgument, "draw_stamp_on: FFT size " + std::to_string(n) + " cannot hold the stamp");
  l.fft_size = l.k_size = n;
  Stamp stamp;
  stamp.x0 = l.x0;
  stamp.y0 = l.y0;
  stamp.fft_size = n;
  stamp.image = core::ImageD(l.nx, l.ny);
  draw(galaxy, l, stamp.image.data(), l.nx, false);
  return stamp;
}

namespace {
// Even sizes below GalSim's minimum_fft_size at which the band inverse (FFTW_ESTIMATE plans) is
// faster than at 128 (measured for a 48-row stamp, relative to 128: 32 0.32, 36 0.37, 40 0.5,
// 44 0.42, 48 0.35, 50 0.44, 56 0.51, 64 0.51, 72 0.70; but 54 0.68, 60 0.95, 80 1.34, 96 1.56,
// 112 1.76: FFTW's estimated plans for those are slow), so above 72 the rule keeps 128.
constexpr int kCompactSizes[] = {32, 36, 40, 44, 48, 50, 56, 64, 72};
// For galaxies whose k values are expensive (de Vaucouleurs, sums: several times an exponential's
// per point), 80 and 96 also pay: their k grid is 40% and 57% of 128's, which outweighs the
// slower transform (measured: bulge + disk and de Vaucouleurs stamps ~20% faster on them).
constexpr int kCompactSizesCostlyK[] = {32, 36, 40, 44, 48, 50, 56, 64, 72, 80, 96};

// A lone exponential, possibly transformed: the cheapest k values (sqrt and a division).
bool cheap_k(const KProfile& galaxy) {
  const psf::Profile* p = &galaxy;
  if (const auto* t = dynamic_cast<const Transform*>(p)) p = t->original().get();
  return dynamic_cast<const Exponential*>(p) != nullptr;
}
// Calibration of folding_estimate (compact_fft_test's spread of exp, deV, bulge + disk): the
// measured error is at most 0.86 of the estimate, typically 0.45 - 0.65.
constexpr double kWingFactor = 1.7, kRingingFactor = 0.85;
}  // namespace

// The stamp read off an n-periodic grid gets, at each pixel p, the light of the profile at p + m n
// for every lattice vector m != 0. Two parts of that light are estimated:
//  * the wings: the nearest copies lie beyond distance d = n - (the stamp's half width + 1) along
//    x or y, on the lines |x| = d (|y| <= half height + 1) and |y| = d. There the convolved
//    profile is taken as flux x PSF (the PSF's power-law wing of a compact galaxy) plus the
//    galaxy's own surface brightness one PSF FWHM closer in (its tail blurred by the PSF core),
//    x pixel area: the PSF's largest at the 4 nearest points plus the galaxy's largest of 9
//    points per line (x kWingFactor for the next copies and the pixel);
//  * the ringing: the k grid ends at Nyquist where F is not zero (1e-4 of the flux for a compact
//    galaxy), and that step makes a tail ~ 1/(2 pi^2 x) x the integral of |F| along the edge,
//    which folds in slowly (~n^-2.5 observed); estimated at d with the edge integral of |F|
//    (x kRingingFactor).
// Calibrated and tested against the exact stamps (tests/core/render/compact_fft_test.cpp).
// One pass over a coarse k grid (period kCoarse pixels, dk = 2 pi / kCoarse, up to Nyquist):
// the stamp's centre pixel (the periodic sum at kCoarse adds the light 24 px away: an upper
// estimate of the centre value, which the drawn stamp's peak then confirms) and the integral of
// |F| along the Nyquist edges kx = pi and ky = pi (trapezoid rule), F = galaxy x PSF x pixel.
Renderer::CoarseK Renderer::coarse_k(const KProfile& galaxy, const StampLayout& l) const {
  constexpr int kCoarse = 24, half = kCoarse / 2;
  const double s = settings_.pixel_scale, dk = 2.0 * kPi / kCoarse;
  const std::shared_ptr<const KTable> table = psf_table(kCoarse, kCoarse);
  const bool real_gal = galaxy.real_k();
  cplx g[half + 1];
  double gr[half + 1];
  CoarseK out;
  double centre = 0, edge = 0;
  cplx phase_x[half + 1], phase_y[kCoarse + 1];  // e^{-i k.shift}, separable
  for (int p = 0; p <= half; ++p) phase_x[p] = std::polar(1.0, -(p * dk) * l.sx);
  for (int p = -half; p <= half; ++p) phase_y[p + half] = std::polar(1.0, -(p * dk) * l.sy);
  for (int py = -half; py <= half; ++py) {
    const std::size_t r = static_cast<std::size_t>(py + half);
    const KLine line{0.0, py * dk / s, dk / s, 0.0, half + 1};
    if (real_gal) {
      std::fill(gr, gr + half + 1, 0.0);
      galaxy.add_k_real(line, 1.0, gr);
      for (int px = 0; px <= half; ++px) g[px] = gr[px];
    } else {
      std::fill(g, g + half + 1, cplx{});
      galaxy.add_k(line, 1.0, g);
    }
    const double wy = std::abs(py) == half ? 0.5 : 1.0;
    for (int px = 0; px <= half; ++px) {
      const cplx f = g[px] * cplx(table->re[r * (half + 1) + px], table->im[r * (half + 1) + px]);
      const double wx = (px == 0 || px == half) ? 1.0 : 2.0;
      centre += wy * wx * (f * phase_x[px] * phase_y[r]).real();
      if (px == half) edge += wy * std::abs(f);                                   // kx = pi, all ky
      if (std::abs(py) == half) edge += (px == 0 || px == half ? 0.5 : 1.0) * std::abs(f);  // ky = +-pi, kx >= 0
    }
  }
  out.centre = centre / (kCoarse * kCoarse);
  out.edge = edge * dk;
  return out;
}

double Renderer::folding_estimate(const KProfile& galaxy, const StampLayout& l, int n) const {
  if (!psf_->compact_ok || !galaxy.analytic_x()) return std::numeric_limits<double>::infinity();
  return folding_estimate(galaxy, l, n, coarse_k(galaxy, l).edge);
}

double Renderer::folding_estimate(const KProfile& galaxy, const StampLayout& l, int n, double edge,
                                  double give_up) const {
  const double s = settings_.pixel_scale, flux = galaxy.flux();
  const psf::Profile& p = *psf_->analytic;
  const double hx = std::max(l.ix, l.nx - l.ix) + 1.0, hy = std::max(l.iy, l.ny - l.iy) + 1.0;
  const double dx = n - hx, dy = n - hy;  // nearest copy along x, along y
  if (!(dx > 0) || !(dy > 0)) return std::numeric_limits<double>::infinity();
  // The cheap part first: a size the ringing alone rules out needs no profile evaluations.
  const double ringing = kRingingFactor * edge / (2 * kPi * kPi * std::min(dx, dy));
  if (!(ringing < give_up)) return ringing;
  // The PSF's wing at the 4 nearest points (for a round PSF, the largest on the lines), then the
  // galaxy's along the lines; the two maxima add (an upper bound of the maximum of the sum).
  double psf_wing = 0;
  for (const auto& [x, y] : {std::pair{dx, 0.0}, std::pair{-dx, 0.0}, std::pair{0.0, dy}, std::pair{0.0, -dy}})
    psf_wing = std::max(psf_wing, std::abs(p.xvalue(x * s, y * s)));
  psf_wing *= std::abs(flux) / p.flux() * s * s * kWingFactor;
  if (!(ringing + psf_wing < give_up)) return ringing + psf_wing;
  const double reach = psf_->fwhm_pixels;
  const auto galaxy_value = [&](double x, double y) {
    const double r = std::hypot(x, y), shrink = r > reach ? (r - reach) / r : 0.0;
    return std::abs(galaxy.xvalue(shrink * x * s, shrink * y * s));
  };
  double worst = 0;
  constexpr int kPoints = 9;
  for (int i = 0; i < kPoints; ++i) {
    const double t = -1.0 + 2.0 * i / (kPoints - 1);
    for (const double sign : {-1.0, 1.0})
      worst = std::max({worst, galaxy_value(sign * dx, t * hy), galaxy_value(t * hx, sign * dy)});
  }
  return ringing + psf_wing + kWingFactor * worst * s * s;
}

int Renderer::draw_compact(const KProfile& galaxy, const StampLayout& l, double* out) const {
  if (!psf_->compact_ok || !galaxy.analytic_x() || l.k_size != l.fft_size) return 0;
  const long long need = std::max<long long>(l.good_size, psf::recentred_size(l.nx, l.ny, l.ix, l.iy));
  const double tolerance = settings_.compact_tolerance;
  // Cheap exits first: no compact size holds the stamp, or even the largest fails against the
  // peak bound (flux x the PSF's central pixel) with the wings alone (no edge integral yet).
  const std::span<const int> sizes = cheap_k(galaxy) ? std::span<const int>(kCompactSizes) : std::span<const int>(kCompactSizesCostlyK);
  const int largest = sizes.back();
  if (need > largest || largest >= l.fft_size) return 0;
  const double peak_bound = std::abs(galaxy.flux()) * psf_->peak_per_flux;
  if (!(folding_estimate(galaxy, l, largest, 0.0, tolerance * peak_bound) < tolerance * peak_bound)) return 0;
  // The peak from the coarse k sum picks the size; the drawn stamp's own peak must confirm it
  // (if not, that peak picks again: at most a second draw).
  const CoarseK coarse = coarse_k(galaxy, l);
  double peak = std::min(std::abs(coarse.centre), peak_bound);
  for (const int n : sizes) {
    if (n < need) continue;
    if (n >= l.fft_size) break;
    const double folding = folding_estimate(galaxy, l, n, coarse.edge, tolerance * peak);
    if (!(folding < tolerance * peak)) continue;
    StampLayout c = l;
    c.fft_size = c.k_size = n;
    draw(galaxy, c, out, l.nx, false);
    peak = 0;
    const std::size_t pixels = static_cast<std::size_t>(l.nx) * static_cast<std::size_t>(l.ny);
    for (std::size_t i = 0; i < pixels; ++i) peak = std::max(peak, std::abs(out[i]));
    if (folding < tolerance * peak) return n;
  }
  return 0;
}

void Renderer::draw_full(const KProfile& galaxy, double x, double y, core::ImageD& image, bool add) const {
  if (image.nx() > 1'000'000 || image.ny() > 1'000'000) core::fail(ErrorCode::kResourceExhausted, "Renderer: image too large");
  const StampLayout l = full_layout(galaxy, x, y, static_cast<int>(image.nx()), static_cast<int>(image.ny()));
  draw(galaxy, l, image.data(), image.nx(), add);
}

// The PSF (x pixel) table for an n x n grid with an nk x nk k grid, made once per size.
std::shared_ptr<const Renderer::KTable> Renderer::psf_table(int n, int nk) const {
  const int half_nk = nk / 2;
  const double s = settings_.pixel_scale;
  const double dk = 2.0 * kPi / n;
  std::shared_ptr<const KTable> table;
  {
    std::lock_guard lock(cache_->mutex);
    auto& slot = cache_->tables[{n, nk}];
    if (!slot) {
      auto t = std::make_shared<KTable>();
      t->n = n;
      t->nk = nk;
      const auto cols = static_cast<std::size_t>(half_nk + 1), rows = static_cast<std::size_t>(nk + 1);
      t->re.assign(rows * cols, 0.0);
      t->im.assign(rows * cols, 0.0);
      if (psf_->analytic) {
        const bool with_pixel = settings_.method == psf::DrawMethod::kAuto;
        std::vector<double> px_sinc(cols), py_sinc(rows);
        for (int p = 0; p <= half_nk; ++p) px_sinc[p] = with_pixel ? psf::pixel_sinc(p * dk / (2 * kPi)) : 1.0;
        for (int p = -half_nk; p <= half_nk; ++p) py_sinc[p + half_nk] = with_pixel ? psf::pixel_sinc(p * dk / (2 * kPi)) : 1.0;
        const psf::Profile& k = *psf_->analytic;
        t->real = k.real_k();
        for (int py = -half_nk; py <= half_nk; ++py) {
          const std::size_t r = static_cast<std::size_t>(py + half_nk);
          for (int px = 0; px <= half_nk; ++px) {
            const cplx v = k.kvalue(px * dk / s, py * dk / s) * (px_sinc[px] * py_sinc[r]);
            t->re[r * cols + px] = v.real();
            t->im[r * cols + px] = v.imag();
          }
        }
      } else {
        // DFT of the PSF image wrapped onto the n x n grid with its centre at index 0.
        const core::Fft2D& fft = core::Fft2D::get(n, n);  // plans under core::fftw_planner_mutex()
        auto real = fft.make_real();
        auto halfp = fft.make_half();
        const core::ImageD& img = psf_->image;
        const int c = static_cast<int>(img.nx() / 2);
        for (int j = 0; j < img.ny(); ++j)
          for (int i = 0; i < img.nx(); ++i)
            real[static_cast<std::size_t>(psf::wrap_index(j - c, n)) * n + psf::wrap_index(i - c, n)] += img(j, i);
        fft.forward(real.data(), halfp.data());
        t->real = false;
        for (int py = -half_nk; py <= half_nk; ++py) {
          const std::size_t r = static_cast<std::size_t>(py + half_nk);
          for (int px = 0; px <= half_nk; ++px) {
            const cplx v = halfp[static_cast<std::size_t>(psf::wrap_index(py, n)) * fft.nkx() + px];
            t->re[r * cols + px] = v.real();
            t->im[r * cols + px] = v.imag();
          }
        }
      }
      slot = std::move(t);
    }
    table = slot;
  }

  return table;
}

void Renderer::draw(const KProfile& galaxy, const StampLayout& l, double* out, std::int64_t stride, bool add) const {
  const int n = l.fft_size, nk = l.k_size, half_nk = nk / 2;
  const double s = settings_.pixel_scale;
  const double dk = 2.0 * kPi / n;

  const std::shared_ptr<const KTable> table = psf_table(n, nk);

  const detail::BandInverse& fft = detail::BandInverse::get(n);
  const int nkx = fft.nkx();
  Scratch& sc = scratch_for(fft, nk);
  double* half = reinterpret_cast<double*>(sc.half.data());  // interleaved re, im
  const auto cols = static_cast<std::size_t>(half_nk + 1);

  // The centring phase e^{-i k.shift}, separable.
  for (int p = 0; p <= half_nk; ++p) {
    const cplx e = std::polar(1.0, -(p * dk) * l.sx);
    sc.fxr[p] = e.real();
    sc.fxi[p] = e.imag();
  }
  for (int p = -half_nk; p <= half_nk; ++p) sc.fy[p + half_nk] = std::polar(1.0, -(p * dk) * l.sy);

  const bool real_gal = galaxy.real_k();
  // Without folding, row py goes to row py mod n (every row is written once, except n/2, which
  // both Nyquist rows reach) and only column n/2 has a Hermitian partner, at row -py: so the half
  // plane needs no clearing, and the partners are added after the rows.
  const bool direct = nk == n;
  if (direct) {
    std::fill(sc.written.begin(), sc.written.end(), 0);
    std::fill(sc.partner_re.begin(), sc.partner_re.end(), 0.0);
    std::fill(sc.partner_im.begin(), sc.partner_im.end(), 0.0);
  } else {
    std::fill_n(sc.half.data(), sc.half.size(), cplx{});
  }
  double* vre = sc.vre.data();
  double* vim = sc.vim.data();
  const double* fxr = sc.fxr.data();
  const double* fxi = sc.fxi.data();
  for (int py = -half_nk; py <= half_nk; ++py) {
    const std::size_t r = static_cast<std::size_t>(py + half_nk);
    const KLine line{0.0, py * dk / s, dk / s, 0.0, half_nk + 1};
    const double* pre = table->re.data() + r * cols;
    const double* pim = table->im.data() + r * cols;
    const double cy = sc.fy[r].real(), sy = sc.fy[r].imag();
    // v(px) = galaxy(k) PSF(k) pixel(k) phase(k), in real arithmetic (std::complex products
    // carry NaN checks that block vectorisation).
    if (real_gal) {
      std::fill(sc.row.begin(), sc.row.end(), 0.0);
      galaxy.add_k_real(line, 1.0, sc.row.data());
      const double* g = sc.row.data();
      if (table->real) {
        for (std::size_t px = 0; px < cols; ++px) {
          const double a = g[px] * pre[px];
          vre[px] = a * (fxr[px] * cy - fxi[px] * sy);
          vim[px] = a * (fxr[px] * sy + fxi[px] * cy);
        }
      } else {
        for (std::size_t px = 0; px < cols; ++px) {
          const double ar = g[px] * pre[px], ai = g[px] * pim[px];
          const double pr = fxr[px] * cy - fxi[px] * sy, pi = fxr[px] * sy + fxi[px] * cy;
          vre[px] = ar * pr - ai * pi;
          vim[px] = ar * pi + ai * pr;
        }
      }
    } else {
      std::fill(sc.crow.begin(), sc.crow.end(), cplx{});
      galaxy.add_k(line, 1.0, sc.crow.data());
      for (std::size_t px = 0; px < cols; ++px) {
        const double gr = sc.crow[px].real(), gi = sc.crow[px].imag();
        const double ar = gr * pre[px] - gi * pim[px], ai = gr * pim[px] + gi * pre[px];
        const double pr = fxr[px] * cy - fxi[px] * sy, pi = fxr[px] * sy + fxi[px] * cy;
        vre[px] = ar * pr - ai * pi;
        vim[px] = ar * pi + ai * pr;
      }
    }
    // Fold onto the stored half plane kx = 0..n/2 (both Nyquist rows and columns included, as
    // GalSim's wrap does); negative kx come from F(-k) = conj F(k).
    if (direct) {
      const int m = psf::wrap_index(py, n);
      double* dst = half + 2 * static_cast<std::size_t>(m) * nkx;
      if (!sc.written[m]) {
        for (std::size_t px = 0; px < cols; ++px) {
          dst[2 * px] = vre[px];
          dst[2 * px + 1] = vim[px];
        }
        sc.written[m] = 1;
      } else {
        for (std::size_t px = 0; px < cols; ++px) {
          dst[2 * px] += vre[px];
          dst[2 * px + 1] += vim[px];
        }
      }
      const int partner = psf::wrap_index(-py, n);
      sc.partner_re[partner] += vre[cols - 1];
      sc.partner_im[partner] -= vim[cols - 1];
    } else {
      psf::fold_k_row(py, half_nk, vre, vim, half, n);
    }
  }
  if (direct) {
    for (int m = 0; m < n; ++m) {
      double* d = half + 2 * (static_cast<std::size_t>(m) * nkx + n / 2);
      d[0] += sc.partner_re[m];
      d[1] += sc.partner_im[m];
    }
  }

  // Inverse FFT: down the columns, then along x only for the rows of the stamp.
  fft.columns(sc.half.data());
  const double norm = 1.0 / (static_cast<double>(n) * n);
  for (int j = 0; j < l.ny; ++j) {
    // Real-space index (x mod n, y mod n) holds the pixel x, y away from the integer centre.
    const cplx* src_row = sc.half.data() + static_cast<std::size_t>(psf::wrap_index(j - l.iy, n)) * nkx;
    std::copy(src_row, src_row + nkx, sc.row_in.data());
    fft.row(sc.row_in.data(), sc.row_out.data());
    psf::copy_wrapped_row(sc.row_out.data(), n, l.ix, l.nx, norm, out + static_cast<std::int64_t>(j) * stride, add);
  }
}

namespace {
// Adds the nx x ny pixels `src` (origin x0, y0 in the field) where they overlap `field`, only
// field rows [row_begin, row_end).
void add_pixels(core::ImageD& field, std::int64_t x0, std::int64_t y0, std::int64_t nx, std::int64_t ny, const double* src,
                std::int64_t row_begin, std::int64_t row_end) {
  row_begin = std::max<std::int64_t>(row_begin, 0);
  row_end = std::min(row_end, field.ny());
  const std::int64_t i0 = std::max<std::int64_t>(0, -x0), j0 = std::max<std::int64_t>(0, row_begin - y0);
  const std::int64_t i1 = std::min<std::int64_t>(nx, field.nx() - x0);
  const std::int64_t j1 = std::min<std::int64_t>(ny, row_end - y0);
  for (std::int64_t j = j0; j < j1; ++j) {
    const double* row = src + j * nx;
    double* dst = field.data() + (y0 + j) * field.nx() + x0;
    for (std::int64_t i = i0; i < i1; ++i) dst[i] += row[i];
  }
}
}  // namespace

void add_stamp(core::ImageD& field, const Stamp& stamp) {
  add_pixels(field, stamp.x0, stamp.y0, stamp.image.nx(), stamp.image.ny(), stamp.image.data(), 0, field.ny());
}

namespace {
// A growing buffer of uninitialised doubles (the stamps of one worker in a block): kept across
// blocks so that stamps neither zero nor fault in fresh memory (page faults were ~10% of a
// cluster field's rendering); addressed by offsets, as growing moves it.
class StampArena {
 public:
  std::size_t append(std::size_t n) {
    if (size_ + n > capacity_) {
      const std::size_t capacity = std::max(2 * capacity_, size_ + n);
      std::unique_ptr<double[]> grown(new double[capacity]);
      std::copy_n(data_.get(), size_, grown.get());
      data_ = std::move(grown);
      capacity_ = capacity;
    }
    const std::size_t offset = size_;
    size_ += n;
    return offset;
  }
  double* at(std::size_t offset) { return data_.get() + offset; }
  void clear() { size_ = 0; }

 private:
  std::unique_ptr<double[]> data_;
  std::size_t size_ = 0, capacity_ = 0;
};
}  // namespace

CatalogRenderStats render_catalog(const std::vector<GalaxySpec>& galaxies, const Renderer& renderer, StampMode mode,
                                  core::ImageD& field, int threads) {
  CatalogRenderStats stats;
  const int workers = std::max(1, core::resolve_threads(threads));
  const GSParams& gsparams = renderer.gsparams();
  // Full mode keeps one field-sized image per galaxy in flight, so its blocks are small.
  const std::size_t block = mode == StampMode::kFull ? static_cast<std::size_t>(workers) : 512;
  const bool full = mode == StampMode::kFull;
  enum class Outcome { kDrawn, kOutside, kNoFlux };
  std::vector<Outcome> outcome(block);
  std::vector<Stamp> stamps(full ? block : 0);
  // Automatic stamps: pixels in the drawing worker's arena.
  struct Placed {
    int worker = 0;
    std::size_t offset = 0;
    StampLayout layout;
  };
  std::vector<Placed> placed(block);
  std::vector<StampArena> arenas(static_cast<std::size_t>(workers));
  for (std::size_t start = 0; start < galaxies.size(); start += block) {
    const std::size_t count = std::min(block, galaxies.size() - start);
    std::atomic<std::size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    for (auto& a : arenas) a.clear();
    const auto work = [&](int worker) {
      try {
        for (std::size_t i; (i = next.fetch_add(1)) < count;) {
          const GalaxySpec& spec = galaxies[start + i];
          const KProfilePtr gal = make_galaxy(spec, gsparams);
          if (!gal) {
            outcome[i] = Outcome::kNoFlux;
            continue;
          }
          if (full) {
            stamps[i].x0 = stamps[i].y0 = 0;
            stamps[i].image = core::ImageD(field.nx(), field.ny());
            renderer.draw_full(*gal, spec.x, spec.y, stamps[i].image);
            outcome[i] = Outcome::kDrawn;
            continue;
          }
          const StampLayout l = renderer.auto_layout(*gal, spec.x, spec.y);
          if (l.x0 + l.nx <= 0 || l.y0 + l.ny <= 0 || l.x0 >= field.nx() || l.y0 >= field.ny()) {
            outcome[i] = Outcome::kOutside;
            continue;
          }
          StampArena& arena = arenas[static_cast<std::size_t>(worker)];
          const std::size_t offset = arena.append(static_cast<std::size_t>(l.nx) * static_cast<std::size_t>(l.ny));
          renderer.draw_auto_into(*gal, l, arena.at(offset));
          placed[i] = {worker, offset, l};
          outcome[i] = Outcome::kDrawn;
        }
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = count;  // stop the others early
      }
    };
    const int n_threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(workers), count));
    if (n_threads <= 1) {
      work(0);
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < n_threads; ++t) pool.emplace_back(work, t);
      for (auto& t : pool) t.join();
    }
    if (error) std::rethrow_exception(error);
    for (std::size_t i = 0; i < count; ++i) {
      switch (outcome[i]) {
        case Outcome::kDrawn: ++stats.drawn; break;
        case Outcome::kOutside: ++stats.outside; break;
        case Outcome::kNoFlux: ++stats.no_flux; break;
      }
    }
    if (full) {
      for (std::size_t i = 0; i < count; ++i) {
        if (outcome[i] != Outcome::kDrawn) continue;
        add_stamp(field, stamps[i]);
        stamps[i].image = core::ImageD();
      }
      continue;
    }
    // Added in catalogue order; the workers take bands of field rows, so every pixel still gets
    // its stamps in catalogue order (the same bits for any thread count).
    const auto add_band = [&](std::int64_t row_begin, std::int64_t row_end) {
      for (std::size_t i = 0; i < count; ++i) {
        if (outcome[i] != Outcome::kDrawn) continue;
        const Placed& p = placed[i];
        add_pixels(field, p.layout.x0, p.layout.y0, p.layout.nx, p.layout.ny,
                   arenas[static_cast<std::size_t>(p.worker)].at(p.offset), row_begin, row_end);
      }
    };
    if (n_threads <= 1) {
      add_band(0, field.ny());
    } else {
      std::vector<std::thread> pool;
      const std::int64_t band = (field.ny() + n_threads - 1) / n_threads;
      for (int t = 0; t < n_threads; ++t) pool.emplace_back(add_band, t * band, std::min(field.ny(), (t + 1) * band));
      for (auto& t : pool) t.join();
    }
  }
  return stats;
}

}  // namespace anacal::render
