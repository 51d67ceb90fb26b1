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
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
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

// PSF (x pixel) on the k grid px = 0..nk/2, py = -nk/2..nk/2 (row py + nk/2).
struct KTable {
  int n = 0, nk = 0;
  bool real = true;
  std::vector<double> re, im;
};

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
  stamp.fft_size = l.fft_size;
  stamp.image = core::ImageD(l.nx, l.ny);
  if (settings_.fft_rule == FftRule::kCompact && draw_compact(galaxy, l, stamp)) return stamp;
  draw(galaxy, l, stamp.image.data(), l.nx, false);
  return stamp;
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
// Even sizes 2^a 3^b 5^c below GalSim's minimum_fft_size (FFTW is fast at them).
constexpr int kCompactSizes[] = {32, 36, 40, 48, 54, 60, 64, 72, 80, 90, 96, 100, 108, 120};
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
//    x pixel area; the largest of 9 points per line (x kWingFactor for the next copies and the pixel);
//  * the ringing: the k grid ends at Nyquist where F is not zero (1e-4 of the flux for a compact
//    galaxy), and that step makes a tail ~ 1/(2 pi^2 x) x the integral of |F| along the edge,
//    which folds in slowly (~n^-2.5 observed); estimated at d with the edge integral of |F|
//    (x kRingingFactor).
// Calibrated and tested against the exact stamps (tests/core/render/compact_fft_test.cpp).
double Renderer::nyquist_edge(const KProfile& galaxy) const {
  const double s = settings_.pixel_scale;
  const bool with_pixel = settings_.method == psf::DrawMethod::kAuto;
  const psf::Profile& p = *psf_->analytic;
  constexpr int kPoints = 16;
  double sum = 0;
  for (int i = 0; i <= kPoints; ++i) {
    const double k = kPi * (-1.0 + 2.0 * i / kPoints), w = (i == 0 || i == kPoints) ? 0.5 : 1.0;
    const double sinc = with_pixel ? psf::pixel_sinc(0.5) * psf::pixel_sinc(k / (2 * kPi)) : 1.0;
    for (const auto& [kx, ky] : {std::pair{kPi, k}, std::pair{k, kPi}})
      sum += w * std::abs(galaxy.kvalue(kx / s, ky / s) * p.kvalue(kx / s, ky / s)) / p.flux() * sinc;
  }
  return sum * (2 * kPi / kPoints);  // both edges, integral over k
}

double Renderer::folding_estimate(const KProfile& galaxy, const StampLayout& l, int n) const {
  if (!psf_->compact_ok || !galaxy.analytic_x()) return std::numeric_limits<double>::infinity();
  return folding_estimate(galaxy, l, n, nyquist_edge(galaxy));
}

double Renderer::folding_estimate(const KProfile& galaxy, const StampLayout& l, int n, double edge) const {
  const double s = settings_.pixel_scale, flux = galaxy.flux();
  const psf::Profile& p = *psf_->analytic;
  const double hx = std::max(l.ix, l.nx - l.ix) + 1.0, hy = std::max(l.iy, l.ny - l.iy) + 1.0;
  const double dx = n - hx, dy = n - hy;  // nearest copy along x, along y
  if (!(dx > 0) || !(dy > 0)) return std::numeric_limits<double>::infinity();
  const double reach = psf_->fwhm_pixels;
  const auto value = [&](double x, double y) {
    const double r = std::hypot(x, y), shrink = r > reach ? (r - reach) / r : 0.0;
    return flux * p.xvalue(x * s, y * s) / p.flux() + galaxy.xvalue(shrink * x * s, shrink * y * s);
  };
  double worst = 0;
  constexpr int kPoints = 9;
  for (int i = 0; i < kPoints; ++i) {
    const double t = -1.0 + 2.0 * i / (kPoints - 1);
    for (const double sign : {-1.0, 1.0}) {
      worst = std::max({worst, std::abs(value(sign * dx, t * hy)), std::abs(value(t * hx, sign * dy))});
    }
  }
  const double ringing = edge / (2 * kPi * kPi * std::min(dx, dy));
  return kWingFactor * worst * s * s + kRingingFactor * ringing;
}

bool Renderer::draw_compact(const KProfile& galaxy, const StampLayout& l, Stamp& stamp) const {
  if (!psf_->compact_ok || !galaxy.analytic_x() || l.k_size != l.fft_size) return false;
  const long long need = std::max<long long>(l.good_size, psf::recentred_size(l.nx, l.ny, l.ix, l.iy));
  const double tolerance = settings_.compact_tolerance;
  // No stamp peak exceeds flux x the PSF's central pixel value: sizes failing against that bound
  // are skipped undrawn; the others are drawn and checked against the stamp's own peak.
  const double peak_bound = std::abs(galaxy.flux()) * psf_->peak_per_flux;
  const double edge = nyquist_edge(galaxy);
  for (const int n : kCompactSizes) {
    if (n < need) continue;
    if (n >= l.fft_size) break;
    const double folding = folding_estimate(galaxy, l, n, edge);
    if (!(folding < tolerance * peak_bound)) continue;
    StampLayout c = l;
    c.fft_size = c.k_size = n;
    draw(galaxy, c, stamp.image.data(), l.nx, false);
    double peak = 0;
    for (const double v : stamp.image.values()) peak = std::max(peak, std::abs(v));
    if (folding < tolerance * peak) {
      stamp.fft_size = n;
      return true;
    }
  }
  return false;
}

void Renderer::draw_full(const KProfile& galaxy, double x, double y, core::ImageD& image, bool add) const {
  if (image.nx() > 1'000'000 || image.ny() > 1'000'000) core::fail(ErrorCode::kResourceExhausted, "Renderer: image too large");
  const StampLayout l = full_layout(galaxy, x, y, static_cast<int>(image.nx()), static_cast<int>(image.ny()));
  draw(galaxy, l, image.data(), image.nx(), add);
}

void Renderer::draw(const KProfile& galaxy, const StampLayout& l, double* out, std::int64_t stride, bool add) const {
  const int n = l.fft_size, nk = l.k_size, half_nk = nk / 2;
  const double s = settings_.pixel_scale;
  const double dk = 2.0 * kPi / n;

  // The PSF (x pixel) table for this grid, made once.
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

void add_stamp(core::ImageD& field, const Stamp& stamp) {
  const std::int64_t i0 = std::max<std::int64_t>(0, -stamp.x0), j0 = std::max<std::int64_t>(0, -stamp.y0);
  const std::int64_t i1 = std::min<std::int64_t>(stamp.image.nx(), field.nx() - stamp.x0);
  const std::int64_t j1 = std::min<std::int64_t>(stamp.image.ny(), field.ny() - stamp.y0);
  for (std::int64_t j = j0; j < j1; ++j) {
    const double* src = stamp.image.data() + j * stamp.image.nx();
    double* dst = field.data() + (stamp.y0 + j) * field.nx() + stamp.x0;
    for (std::int64_t i = i0; i < i1; ++i) dst[i] += src[i];
  }
}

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
  std::vector<Stamp> stamps(block);
  for (std::size_t start = 0; start < galaxies.size(); start += block) {
    const std::size_t count = std::min(block, galaxies.size() - start);
    std::atomic<std::size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    const auto work = [&] {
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
          stamps[i] = renderer.draw_stamp(*gal, spec.x, spec.y);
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
      work();
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < n_threads; ++t) pool.emplace_back(work);
      for (auto& t : pool) t.join();
    }
    if (error) std::rethrow_exception(error);
    for (std::size_t i = 0; i < count; ++i) {
      switch (outcome[i]) {
        case Outcome::kDrawn:
          add_stamp(field, stamps[i]);
          stamps[i].image = core::ImageD();
          ++stats.drawn;
          break;
        case Outcome::kOutside: ++stats.outside; break;
        case Outcome::kNoFlux: ++stats.no_flux; break;
      }
    }
  }
  return stats;
}

}  // namespace anacal::render
