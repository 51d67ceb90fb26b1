#include "anacal/halo/power_spectrum.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/cosmology/integrate.h"
#include "checks.h"
#include "colossus_sigma.h"
#include "spline.h"

namespace anacal::halo {
namespace {

constexpr double kPi = std::numbers::pi;
// σ(R) integration: k from kKMin (h/Mpc; colossus never goes below 1e-7) to x = kR = kXMax.
constexpr double kKMin = 1e-7;
constexpr double kXMax = 600.0;
constexpr double kBaoMax = 5.0;  // h/Mpc; beyond, the wiggles are < 1e-5 of T

// Top-hat window W(x) = 3 (sin x − x cos x)/x³ and x dW/dx, with series below x = 1e-2 where the
// closed forms cancel catastrophically.
void tophat(double x, double& w, double& x_dw) {
  if (x < 1e-2) {
    const double x2 = x * x;
    w = 1.0 - x2 / 10.0 + x2 * x2 / 280.0;
    x_dw = -x2 / 5.0 + x2 * x2 / 70.0;
    return;
  }
  const double s = std::sin(x), c = std::cos(x), x2 = x * x, x3 = x2 * x;
  w = 3.0 * (s - x * c) / x3;
  x_dw = (3.0 * x2 * s - 9.0 * s + 9.0 * x * c) / x3;
}

// T̃0(k, α, β), eqs. 19–20, with q = k/(13.41 k_eq).
double eh98_t0(double q, double alpha, double beta) {
  const double l = std::log(std::numbers::e + 1.8 * beta * q);
  const double c = 14.2 / alpha + 386.0 / (1.0 + 69.9 * std::pow(q, 1.08));
  return l / (l + c * q * q);
}

// EH98 zero-baryon fit (eqs. 26–31).
double eh98_zero_baryon(double k_h, double h, double om0, double ob0, double tcmb) {
  const double fb = ob0 / om0, omh2 = om0 * h * h, obh2 = ob0 * h * h, theta = tcmb / 2.7;
  const double k = k_h * h;
  const double s = 44.5 * std::log(9.83 / omh2) / std::sqrt(1.0 + 10.0 * std::pow(obh2, 0.75));
  const double ag = 1.0 - 0.328 * std::log(431.0 * omh2) * fb + 0.38 * std::log(22.3 * omh2) * fb * fb;
  const double gamma = om0 * h * (ag + (1.0 - ag) / (1.0 + std::pow(0.43 * k * s, 4)));
  const double q = k_h * theta * theta / gamma;
  const double l0 = std::log(2.0 * std::numbers::e + 1.8 * q);
  const double c0 = 14.2 + 731.0 / (1.0 + 62.5 * q);
  return l0 / (l0 + c0 * q * q);
}

}  // namespace

// Eisenstein & Hu 1998 (ApJ 496, 605), eqs. 2–24, with baryon oscillations. k in h/Mpc.
LinearPowerSpectrum::Eh98::Eh98(double h_, double om0_, double ob0_, double tcmb)
    : h(h_), om0(om0_), ob0(ob0_), theta(tcmb / 2.7) {
  const double omh2 = om0 * h * h, obh2 = ob0 * h * h, t2 = theta * theta, t4 = t2 * t2;
  fb = ob0 / om0;
  fc = (om0 - ob0) / om0;
  const double zeq = 2.50e4 * omh2 / t4;                                         // eq. 2
  keq = 7.46e-2 * omh2 / t2;                                                      // eq. 3, 1/Mpc
  const double b1 = 0.313 * std::pow(omh2, -0.419) * (1.0 + 0.607 * std::pow(omh2, 0.674));
  const double b2 = 0.238 * std::pow(omh2, 0.223);
  const double zd = 1291.0 * std::pow(omh2, 0.251) / (1.0 + 0.659 * std::pow(omh2, 0.828)) *
                    (1.0 + b1 * std::pow(obh2, b2));                               // eq. 4
  const double rd = 31.5 * obh2 / t4 / (zd / 1e3), req = 31.5 * obh2 / t4 / (zeq / 1e3);  // eq. 5
  s = 2.0 / (3.0 * keq) * std::sqrt(6.0 / req) *
      std::log((std::sqrt(1.0 + rd) + std::sqrt(rd + req)) / (1.0 + std::sqrt(req)));  // eq. 6
  ksilk = 1.6 * std::pow(obh2, 0.52) * std::pow(omh2, 0.73) * (1.0 + std::pow(10.4 * omh2, -0.95));  // eq. 7
  const double a1 = std::pow(46.9 * omh2, 0.670) * (1.0 + std::pow(32.1 * omh2, -0.532));
  const double a2 = std::pow(12.0 * omh2, 0.424) * (1.0 + std::pow(45.0 * omh2, -0.582));
  ac = std::pow(a1, -fb) * std::pow(a2, -fb * fb * fb);                            // eq. 11
  const double bb1 = 0.944 / (1.0 + std::pow(458.0 * omh2, -0.708));
  const double bb2 = std::pow(0.395 * omh2, -0.0266);
  bc = 1.0 / (1.0 + bb1 * (std::pow(fc, bb2) - 1.0));                              // eq. 12
  const double y = (1.0 + zeq) / (1.0 + zd);
  const double sy = std::sqrt(1.0 + y);
  const double gy = y * (-6.0 * sy + (2.0 + 3.0 * y) * std::log((sy + 1.0) / (sy - 1.0)));  // eq. 15
  ab = 2.07 * keq * s * std::pow(1.0 + rd, -0.75) * gy;                            // eq. 14
  bb = 0.5 + fb + (3.0 - 2.0 * fb) * std::sqrt(17.2 * omh2 * 17.2 * omh2 + 1.0);   // eq. 24
  bnode = 8.41 * std::pow(omh2, 0.435);                                            // eq. 23
}

double LinearPowerSpectrum::Eh98::operator()(double k_h) const {
  const double k = k_h * h;  // 1/Mpc
  const double q = k / (13.41 * keq);
  const double ks = k * s;
  const double f = 1.0 / (1.0 + std::pow(ks / 5.4, 4));                            // eq. 18
  const double tc = f * eh98_t0(q, 1.0, bc) + (1.0 - f) * eh98_t0(q, ac, bc);  // eq. 17
  const double st = s / std::cbrt(1.0 + std::pow(bnode / ks, 3));                  // eq. 22
  const double tb = (eh98_t0(q, 1.0, 1.0) / (1.0 + (ks / 5.2) * (ks / 5.2)) +
                     ab / (1.0 + std::pow(bb / ks, 3)) * std::exp(-std::pow(k / ksilk, 1.4))) *
                    std::sin(k * st) / (k * st);                                    // eq. 21
  return fb * tb + fc * tc;                                                         // eq. 16
}

LinearPowerSpectrum::LinearPowerSpectrum(const HaloCosmologyParams& p)
    : eh_((validate(p), Eh98(p.h, p.omega_m0, p.omega_b0, p.t_cmb0))),
      zero_baryon_(p.transfer == TransferModel::kEisenstein98ZeroBaryon),
      h_(p.h),
      om0_(p.omega_m0),
      ob0_(p.omega_b0),
      tcmb_(p.t_cmb0),
      n_s_(p.n_s) {
  sound_horizon_mpc_h_ = eh_.s * p.h;
  if (p.sigma_interpolation == SigmaInterpolation::kColossusSpline) {
    // colossus' P(k) lookup table: log10 P on log10 k nodes, 10/30/60/20/10 uniform bins in the
    // regions 1e-20, 1e-4, 5e-2, 1, 1e6, 1e20 h/Mpc, not-a-knot cubic spline (its σ nodes
    // integrate this interpolant, not the exact EH98).
    const double edges[] = {-20.0, -4.0, std::log10(5e-2), 0.0, 6.0, 20.0};
    const int bins[] = {10, 30, 60, 20, 10};
    for (int i = 0; i < 5; ++i) {
      const double w = (edges[i + 1] - edges[i]) / bins[i];
      for (int j = 0; j < bins[i] + (i == 4 ? 1 : 0); ++j) table_x_.push_back(edges[i] + j * w);
    }
    for (double lk : table_x_) {
      const double k = std::pow(10.0, lk), tk = transfer_unchecked(k);
      table_y_.push_back(std::log10(tk * tk * std::pow(k, p.n_s)));
    }
    table_m_ = detail::not_a_knot_second_derivatives(table_x_, table_y_);
  }
  // σ8: norm = (σ8 / σ_unnorm(8 Mpc/h))².
  norm_ = p.sigma8 * p.sigma8 / sigma2_unnormalised(8.0, nullptr);
  if (p.sigma_interpolation == SigmaInterpolation::kColossusSpline) {
    // colossus normalises with its own quad of the exact spectrum (5.7e-6 off the integral for
    // planck18); P(k) and every σ then carry that norm.
    const double n_s = p.n_s;
    const double s8 = detail::colossus_sigma(8.0, [&](double k) {
      const double t = transfer_unchecked(k);
      return t * t * std::pow(k, n_s);
    });
    norm_ = p.sigma8 * p.sigma8 / (s8 * s8);
  }
}

double LinearPowerSpectrum::transfer_unchecked(double k_h) const {
  return zero_baryon_ ? eh98_zero_baryon(k_h, h_, om0_, ob0_, tcmb_) : eh_(k_h);
}

double LinearPowerSpectrum::transfer(double k_h) const {
  detail::check_positive(k_h, "k");
  return transfer_unchecked(k_h);
}

double LinearPowerSpectrum::colossus_table_shape(double k) const {
  if (table_x_.empty()) core::fail(core::ErrorCode::kInternal, "colossus_table_shape: the P(k) table exists only with sigma_interpolation kColossusSpline");
  const std::vector<double>& x = table_x_;
  const std::vector<double>& y = table_y_;
  const std::vector<double>& m = table_m_;
  const double lk = std::log10(k);
  std::size_t lo = 0, hi = x.size() - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (x[mid] > lk ? hi : lo) = mid;
  }
  const double h = x[hi] - x[lo], a = (x[hi] - lk) / h, b = (lk - x[lo]) / h;
  return std::pow(10.0, a * y[lo] + b * y[hi] + ((a * a * a - a) * m[lo] + (b * b * b - b) * m[hi]) * h * h / 6.0);
}

// (1/2π²) ∫ T² k^{n_s} k³ W²(kR) d ln k without the σ8 norm, and optionally d/d ln R of it.
// Below k1 = min(1/R, 1/s) the integrand is smooth: panels of width 1/2 in ln k. Above, linear-k
// panels half an oscillation wide: of the window (π/R) and, up to kBaoMax, of the baryon wiggles
// (π/s, s the EH98 sound horizon); the window's x^-4 decay ends the integral at x = kXMax.
double LinearPowerSpectrum::sigma2_unnormalised(double r, double* dsigma2_dlnr, bool colossus_pk) const {
  const double n_s = n_s_;
  const bool pk_table = colossus_pk;
  const auto& rule = cosmology::gauss_legendre(10);
  double s2 = 0.0, ds2 = 0.0;
  auto add = [&](double k, double weight_dlnk) {
    double pk;
    if (pk_table) {
      pk = colossus_table_shape(k);
    } else {
      const double t = transfer_unchecked(k);
      pk = t * t * std::pow(k, n_s);
    }
    double w, x_dw;
    tophat(k * r, w, x_dw);
    const double pk3 = pk * k * k * k * weight_dlnk;
    s2 += pk3 * w * w;
    ds2 += pk3 * 2.0 * w * x_dw;
  };
  auto panel_lnk = [&](double lo, double hi) {
    const double half = 0.5 * (hi - lo), mid = lo + half;
    for (std::size_t i = 0; i < rule.nodes.size(); ++i) add(std::exp(mid + half * rule.nodes[i]), half * rule.weights[i]);
  };
  auto panel_k = [&](double lo, double hi) {
    const double half = 0.5 * (hi - lo), mid = lo + half;
    for (std::size_t i = 0; i < rule.nodes.size(); ++i) {
      const double k = mid + half * rule.nodes[i];
      add(k, half * rule.weights[i] / k);
    }
  };
  const double k_max = kXMax / r;
  const double k1 = std::min({1.0 / r, 1.0 / sound_horizon_mpc_h_, k_max});
  const double lk0 = std::log(kKMin), lk1 = std::log(k1);
  if (lk1 > lk0) {
    const int panels = static_cast<int>(std::ceil((lk1 - lk0) / 0.5));
    const double width = (lk1 - lk0) / panels;
    for (int j = 0; j < panels; ++j) panel_lnk(lk0 + j * width, lk0 + (j + 1) * width);
  }
  for (double lo = std::max(k1, kKMin); lo < k_max;) {
    double step = std::min(kPi / r, 0.5 * lo);  // half a window period, and at most 1/2 in ln k
    if (lo < kBaoMax) step = std::min(step, kPi / sound_horizon_mpc_h_);
    const double hi = std::min(lo + step, k_max);
    panel_k(lo, hi);
    lo = hi;
  }
  const double f = 1.0 / (2.0 * kPi * kPi);
  if (dsigma2_dlnr) *dsigma2_dlnr = ds2 * f;
  return s2 * f;
}

}  // namespace anacal::halo
