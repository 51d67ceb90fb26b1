#include "anacal/halo/linear_power.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/cosmology/integrate.h"
#include "colossus_sigma.h"

namespace anacal::halo {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kHubbleDistanceMpcH = 2997.92458;  // c / (100 km/s/Mpc) in Mpc/h
// colossus' photon density constant (4 σ_SB T⁴ / c³ / ρ_c0 h², its newest literal; an older
// one, 4.48131796342e-7, changes Ω_r by 3e-5 and nothing here by more than 1e-8) and 7/8 (4/11)^{4/3}.
constexpr double kOmegaGammaT4H2 = 4.4814665013636476e-07;
constexpr double kNuPerGamma = 0.22710731766;

// σ(R) integration: k from kKMin (h/Mpc; colossus never goes below 1e-7) to x = kR = kXMax.
constexpr double kKMin = 1e-7;
constexpr double kXMax = 600.0;
constexpr double kBaoMax = 5.0;  // h/Mpc; beyond, the wiggles are < 1e-5 of T
// σ table: ln R nodes on [ln 1e-3, ln 1e3] Mpc/h.
constexpr double kTableLnRMin = -6.907755278982137, kTableLnRMax = 6.907755278982137;
constexpr int kTableNodes = 281;

[[noreturn]] void invalid(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg.precision(17);
  msg << what << " " << rule << " (got " << value << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

void check_redshift(double z, const char* what) {
  if (!std::isfinite(z) || z < 0) invalid(what, z, "must be a finite redshift >= 0");
}

void check_positive(double v, const char* what) {
  if (!std::isfinite(v) || v <= 0) invalid(what, v, "must be finite and > 0");
}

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

// Eisenstein & Hu 1998 (ApJ 496, 605), eqs. 2–24, with baryon oscillations. k in h/Mpc.
struct Eh98 {
  double h, om0, ob0, theta;
  double fb, fc;                // Ω_b/Ω_m, Ω_c/Ω_m
  double keq, s, ksilk, ac, bc, ab, bb, bnode;

  Eh98(double h_, double om0_, double ob0_, double tcmb) : h(h_), om0(om0_), ob0(ob0_), theta(tcmb / 2.7) {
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

  // T̃0(k, α, β), eqs. 19–20, with q = k/(13.41 k_eq).
  static double t0(double q, double alpha, double beta) {
    const double l = std::log(std::numbers::e + 1.8 * beta * q);
    const double c = 14.2 / alpha + 386.0 / (1.0 + 69.9 * std::pow(q, 1.08));
    return l / (l + c * q * q);
  }

  double operator()(double k_h) const {
    const double k = k_h * h;  // 1/Mpc
    const double q = k / (13.41 * keq);
    const double ks = k * s;
    const double f = 1.0 / (1.0 + std::pow(ks / 5.4, 4));                            // eq. 18
    const double tc = f * t0(q, 1.0, bc) + (1.0 - f) * t0(q, ac, bc);                 // eq. 17
    const double st = s / std::cbrt(1.0 + std::pow(bnode / ks, 3));                  // eq. 22
    const double tb = (t0(q, 1.0, 1.0) / (1.0 + (ks / 5.2) * (ks / 5.2)) +
                       ab / (1.0 + std::pow(bb / ks, 3)) * std::exp(-std::pow(k / ksilk, 1.4))) *
                      std::sin(k * st) / (k * st);                                    // eq. 21
    return fb * tb + fc * tc;                                                         // eq. 16
  }
};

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

HaloCosmologyParams HaloCosmologyParams::colossus_planck18() { return {}; }

HaloCosmologyParams HaloCosmologyParams::covariance_lss() {
  HaloCosmologyParams p;
  p.name = "covariance_lss";
  p.omega_b0 = 0.045;
  p.n_s = 0.963;
  p.relativistic_species = false;
  return p;
}

// colossus' P(k) lookup table: log10 P on log10 k nodes, 10/30/60/20/10 uniform bins in the
// regions 1e-20, 1e-4, 5e-2, 1, 1e6, 1e20 h/Mpc, not-a-knot cubic spline (its σ nodes integrate
// this interpolant, not the exact EH98).
struct PkTable {
  std::vector<double> x, y, m;
  double eval(double k) const {
    const double lk = std::log10(k);
    std::size_t lo = 0, hi = x.size() - 1;
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (x[mid] > lk ? hi : lo) = mid;
    }
    const double h = x[hi] - x[lo], a = (x[hi] - lk) / h, b = (lk - x[lo]) / h;
    return std::pow(10.0, a * y[lo] + b * y[hi] + ((a * a * a - a) * m[lo] + (b * b * b - b) * m[hi]) * h * h / 6.0);
  }
};

struct HaloCosmology::Transfer {
  Eh98 eh;
  bool zero_baryon;
  double h, om0, ob0, tcmb;
  double sound_horizon_mpc_h;
  PkTable pk_table;
  double operator()(double k_h) const { return zero_baryon ? eh98_zero_baryon(k_h, h, om0, ob0, tcmb) : eh(k_h); }
};

struct HaloCosmology::SigmaTable {
  std::vector<double> ln_sigma, slope;  // kAccurate: ln σ(R, 0) and d ln σ / d ln R at the nodes
  double step = 0;
  std::vector<double> log_r, log_sigma, second;  // kColossusSpline: log10 R, log10 σ, y''
  std::vector<double> inv_x, inv_y, inv_m;         // kColossusSpline: the inverse spline R(σ)
  std::vector<double> growth_x, growth_y, growth_m;  // kColossusSpline: ln(1 + z), D, y''
};

namespace {

// colossus' σ table nodes: 19 values of log10 R, dense towards R_max = 1e3 Mpc/h
// (log R = 3 − 10^{u} + 1, u uniform on [0, log10(16)]).
std::vector<double> colossus_sigma_nodes() {
  const double max_loglog = std::log10(16.0);
  std::vector<double> out;
  for (int i = 18; i >= 0; --i) out.push_back(3.0 - std::pow(10.0, i * max_loglog / 18.0) + 1.0);
  return out;
}

// Second derivatives of the not-a-knot cubic spline through (x, y) (what FITPACK's interpolating
// k = 3 spline, scipy InterpolatedUnivariateSpline, is). Dense elimination: n is small.
std::vector<double> not_a_knot_second_derivatives(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  std::vector<std::vector<double>> a(n, std::vector<double>(n + 1, 0.0));
  std::vector<double> h(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) h[i] = x[i + 1] - x[i];
  // Third derivative continuous at x1 and x_{n-2}.
  a[0][0] = -1.0 / h[0];
  a[0][1] = 1.0 / h[0] + 1.0 / h[1];
  a[0][2] = -1.0 / h[1];
  for (std::size_t i = 1; i + 1 < n; ++i) {
    a[i][i - 1] = h[i - 1];
    a[i][i] = 2.0 * (h[i - 1] + h[i]);
    a[i][i + 1] = h[i];
    a[i][n] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
  }
  a[n - 1][n - 3] = -1.0 / h[n - 3];
  a[n - 1][n - 2] = 1.0 / h[n - 3] + 1.0 / h[n - 2];
  a[n - 1][n - 1] = -1.0 / h[n - 2];
  for (std::size_t c = 0; c < n; ++c) {  // Gaussian elimination with partial pivoting
    std::size_t p = c;
    for (std::size_t r = c + 1; r < n; ++r)
      if (std::abs(a[r][c]) > std::abs(a[p][c])) p = r;
    std::swap(a[c], a[p]);
    for (std::size_t r = c + 1; r < n; ++r) {
      const double f = a[r][c] / a[c][c];
      for (std::size_t k = c; k <= n; ++k) a[r][k] -= f * a[c][k];
    }
  }
  std::vector<double> m(n);
  for (std::size_t r = n; r-- > 0;) {
    double s = a[r][n];
    for (std::size_t k = r + 1; k < n; ++k) s -= a[r][k] * m[k];
    m[r] = s / a[r][r];
  }
  return m;
}

void spline_eval(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& m, double v,
                 double& value, double& slope) {
  std::size_t i = 0;
  while (i + 2 < x.size() && v > x[i + 1]) ++i;
  const double h = x[i + 1] - x[i], a = (x[i + 1] - v) / h, b = (v - x[i]) / h;
  value = a * y[i] + b * y[i + 1] + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * h * h / 6.0;
  slope = (y[i + 1] - y[i]) / h + ((1.0 - 3.0 * a * a) * m[i] + (3.0 * b * b - 1.0) * m[i + 1]) * h / 6.0;
}

}  // namespace

HaloCosmology::HaloCosmology(const HaloCosmologyParams& params) : params_(params) {
  const HaloCosmologyParams& p = params_;
  check_positive(p.h, "halo cosmology h");
  if (!std::isfinite(p.omega_m0) || p.omega_m0 <= 0 || p.omega_m0 > 1) invalid("halo cosmology omega_m0", p.omega_m0, "must be in (0, 1]");
  if (!std::isfinite(p.omega_b0) || p.omega_b0 <= 0 || p.omega_b0 >= p.omega_m0)
    invalid("halo cosmology omega_b0", p.omega_b0, "must be in (0, omega_m0) for the EH98 transfer function");
  check_positive(p.sigma8, "halo cosmology sigma8");
  if (!std::isfinite(p.n_s) || p.n_s < 0 || p.n_s > 2) invalid("halo cosmology n_s", p.n_s, "must be in [0, 2]");
  check_positive(p.t_cmb0, "halo cosmology t_cmb0");
  if (!std::isfinite(p.n_eff) || p.n_eff < 0) invalid("halo cosmology n_eff", p.n_eff, "must be >= 0");

  if (p.relativistic_species) {
    const double og = kOmegaGammaT4H2 * std::pow(p.t_cmb0, 4) / (p.h * p.h);
    omega_r0_ = og * (1.0 + kNuPerGamma * p.n_eff);
  }
  omega_de0_ = 1.0 - p.omega_m0 - omega_r0_;

  transfer_ = std::make_shared<Transfer>(Transfer{Eh98(p.h, p.omega_m0, p.omega_b0, p.t_cmb0),
                                                  p.transfer == TransferModel::kEisenstein98ZeroBaryon, p.h,
                                                  p.omega_m0, p.omega_b0, p.t_cmb0, 0.0, {}});
  {
    auto* t = const_cast<Transfer*>(transfer_.get());
    t->sound_horizon_mpc_h = t->eh.s * p.h;
    if (p.sigma_interpolation == SigmaInterpolation::kColossusSpline) {
      const double edges[] = {-20.0, -4.0, std::log10(5e-2), 0.0, 6.0, 20.0};
      const int bins[] = {10, 30, 60, 20, 10};
      for (int i = 0; i < 5; ++i) {
        const double w = (edges[i + 1] - edges[i]) / bins[i];
        for (int j = 0; j < bins[i] + (i == 4 ? 1 : 0); ++j) t->pk_table.x.push_back(edges[i] + j * w);
      }
      for (double lk : t->pk_table.x) {
        const double k = std::pow(10.0, lk), tk = (*t)(k);
        t->pk_table.y.push_back(std::log10(tk * tk * std::pow(k, p.n_s)));
      }
      t->pk_table.m = not_a_knot_second_derivatives(t->pk_table.x, t->pk_table.y);
    }
  }
  // Unnormalised D(0), then σ8: norm = (σ8 / σ_unnorm(8 Mpc/h))². The memo is off (id 0) until
  // D(0) is known.
  growth0_ = growth_unnormalised(0.0);
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
  norm_ = 1.0;
  norm_ = p.sigma8 * p.sigma8 / sigma2_integrals(8.0, nullptr);
  if (p.sigma_interpolation == SigmaInterpolation::kColossusSpline) {
    // colossus normalises with its own quad of the exact spectrum (5.7e-6 off the integral for
    // planck18); P(k) and every σ then carry that norm.
    const Transfer& tf = *transfer_;
    const double n_s = p.n_s;
    const double s8 = detail::colossus_sigma(8.0, [&](double k) {
      const double t = tf(k);
      return t * t * std::pow(k, n_s);
    });
    norm_ = p.sigma8 * p.sigma8 / (s8 * s8);
  }

  auto table = std::make_shared<SigmaTable>();
  if (p.sigma_interpolation == SigmaInterpolation::kColossusSpline) {
    // colossus' growth table: 50 nodes uniform in ln(1 + z) from z = −0.998 to 500, spline in
    // ln(1 + z); its high-z nodes (radiation-era formula) are > 7 nodes from z < 2 and matter
    // there at < 1e-7, so the integral stands in for them.
    const double x0 = std::log(0.002), x1 = std::log(501.0);
    for (int j = 0; j < 50; ++j) {
      const double x = x0 + (x1 - x0) * j / 49.0;
      table->growth_x.push_back(x);
      table->growth_y.push_back(growth_unnormalised(std::expm1(x)) / growth0_);
    }
    table->growth_m = not_a_knot_second_derivatives(table->growth_x, table->growth_y);
    table->log_r = colossus_sigma_nodes();
    // Node values as colossus computes them: its quad over its P(k) spline (times the norm).
    const PkTable& pk = transfer_->pk_table;
    const double norm = norm_;
    for (double lr : table->log_r)
      table->log_sigma.push_back(std::log10(detail::colossus_sigma(std::pow(10.0, lr), [&](double k) { return norm * pk.eval(k); })));
    table->second = not_a_knot_second_derivatives(table->log_r, table->log_sigma);
    // colossus inverts σ(R) with a second spline through the same nodes, log10 R(log10 σ).
    table->inv_x.assign(table->log_sigma.rbegin(), table->log_sigma.rend());
    table->inv_y.assign(table->log_r.rbegin(), table->log_r.rend());
    table->inv_m = not_a_knot_second_derivatives(table->inv_x, table->inv_y);
    table_ = table;
    return;
  }
  table->step = (kTableLnRMax - kTableLnRMin) / (kTableNodes - 1);
  table->ln_sigma.resize(kTableNodes);
  table->slope.resize(kTableNodes);
  for (int i = 0; i < kTableNodes; ++i) {
    double ds2 = 0;
    const double s2 = norm_ * sigma2_integrals(std::exp(kTableLnRMin + i * table->step), &ds2);
    table->ln_sigma[i] = 0.5 * std::log(s2);
    table->slope[i] = 0.5 * norm_ * ds2 / s2;
  }
  table_ = table;
}

double HaloCosmology::efunc(double z) const {
  check_redshift(z, "z");
  const double a1 = 1.0 + z;
  return std::sqrt(params_.omega_m0 * a1 * a1 * a1 + omega_r0_ * a1 * a1 * a1 * a1 + omega_de0_);
}

double HaloCosmology::omega_m(double z) const {
  const double e = efunc(z), a1 = 1.0 + z;
  return params_.omega_m0 * a1 * a1 * a1 / (e * e);
}

double HaloCosmology::rho_crit_h2(double z) const {
  const double e = efunc(z);
  return kRhoCrit0H2 * e * e;
}

double HaloCosmology::comoving_distance_mpc_h(double z) const {
  check_redshift(z, "z");
  if (z == 0) return 0.0;
  return kHubbleDistanceMpcH * cosmology::integrate([this](double zz) { return 1.0 / efunc(zz); }, 0.0, z, 1e-13);
}

double HaloCosmology::dvolume_dz_dsr_mpc3_h3(double z) const {
  const double chi = comoving_distance_mpc_h(z);
  return kHubbleDistanceMpcH * chi * chi / efunc(z);
}

double HaloCosmology::shell_volume_mpc3_h3(double z1, double z2, double solid_angle_sr) const {
  check_redshift(z1, "z1");
  if (!std::isfinite(z2) || z2 < z1) invalid("z2", z2, "must be finite and >= z1");
  check_positive(solid_angle_sr, "solid angle");
  const double c1 = comoving_distance_mpc_h(z1), c2 = comoving_distance_mpc_h(z2);
  return solid_angle_sr / 3.0 * (c2 * c2 * c2 - c1 * c1 * c1);
}

// D ∝ E_D(a) ∫_0^a da'/(a' E_D(a'))³ with (a E_D)² = Ω_m0/a + L a², L = Ω_de0 + Ω_r0: with
// a = u² the integrand 2u⁴/(Ω_m0 + L u⁶)^{3/2} is smooth at 0. Valid for any z > −1.
double HaloCosmology::growth_unnormalised(double z) const {
  const double om = params_.omega_m0, l = omega_de0_ + omega_r0_;
  const double a = 1.0 / (1.0 + z);
  const double integral = cosmology::integrate(
      [om, l](double u) {
        const double u2 = u * u, u6 = u2 * u2 * u2;
        return 2.0 * u2 * u2 / std::pow(om + l * u6, 1.5);
      },
      0.0, std::sqrt(a), 1e-14);
  return 2.5 * om * std::sqrt(om / (a * a * a) + l) * integral;
}

double HaloCosmology::growth_factor_exact(double z) const {
  check_redshift(z, "z");
  // Fits evaluate many halos at one redshift: remember the last D(z) per thread.
  thread_local std::uint64_t memo_id = 0;
  thread_local double memo_z = -1, memo_d = 0;
  if (memo_id == id_ && memo_z == z && id_ != 0) return memo_d;
  const double d = growth_unnormalised(z) / growth0_;
  if (id_ != 0) memo_id = id_, memo_z = z, memo_d = d;
  return d;
}

double HaloCosmology::growth_factor_derivative_exact(double z) const {
  check_redshift(z, "z");
  const double om = params_.omega_m0, l = omega_de0_ + omega_r0_;
  const double a1 = 1.0 + z;
  const double e_d = std::sqrt(om * a1 * a1 * a1 + l);
  const double d = growth_factor_exact(z) * growth0_;  // unnormalised
  const double integral = d / (2.5 * om * e_d);        // ∫_z^∞ (1 + z')/E_D³ dz'
  const double de_dz = 1.5 * om * a1 * a1 / e_d;
  return 2.5 * om * (de_dz * integral - e_d * a1 / (e_d * e_d * e_d)) / growth0_;
}

double HaloCosmology::growth_factor(double z) const {
  if (!table_ || table_->growth_x.empty()) return growth_factor_exact(z);
  check_redshift(z, "z");
  if (z == 0) return 1.0;  // colossus special-cases z = 0 too
  double v, s;
  spline_eval(table_->growth_x, table_->growth_y, table_->growth_m, std::log1p(z), v, s);
  return v;
}

double HaloCosmology::growth_factor_derivative(double z) const {
  if (!table_ || table_->growth_x.empty()) return growth_factor_derivative_exact(z);
  check_redshift(z, "z");
  double v, s;
  spline_eval(table_->growth_x, table_->growth_y, table_->growth_m, std::log1p(z), v, s);
  return s / (1.0 + z);
}

double HaloCosmology::growth_alpha_eff(double z) const {
  return -(1.0 + z) * growth_factor_derivative(z) / growth_factor(z);
}

double HaloCosmology::transfer(double k_h) const {
  check_positive(k_h, "k");
  return (*transfer_)(k_h);
}

double HaloCosmology::power_linear(double k_h, double z) const {
  const double t = transfer(k_h);
  const double d = growth_factor(z);
  return norm_ * t * t * std::pow(k_h, params_.n_s) * d * d;
}

// (1/2π²) ∫ T² k^{n_s} k³ W²(kR) d ln k without the σ8 norm, and optionally d/d ln R of it.
// Below k1 = min(1/R, 1/s) the integrand is smooth: panels of width 1/2 in ln k. Above, linear-k
// panels half an oscillation wide: of the window (π/R) and, up to kBaoMax, of the baryon wiggles
// (π/s, s the EH98 sound horizon); the window's x^-4 decay ends the integral at x = kXMax.
double HaloCosmology::sigma2_integrals(double r, double* dsigma2_dlnr, bool colossus_pk) const {
  const double n_s = params_.n_s;
  const Transfer& tf = *transfer_;
  const PkTable* pk_table = colossus_pk ? &tf.pk_table : nullptr;
  const auto& rule = cosmology::gauss_legendre(10);
  double s2 = 0.0, ds2 = 0.0;
  auto add = [&](double k, double weight_dlnk) {
    double pk;
    if (pk_table) {
      pk = pk_table->eval(k);
    } else {
      const double t = tf(k);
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
  const double k1 = std::min({1.0 / r, 1.0 / tf.sound_horizon_mpc_h, k_max});
  const double lk0 = std::log(kKMin), lk1 = std::log(k1);
  if (lk1 > lk0) {
    const int panels = static_cast<int>(std::ceil((lk1 - lk0) / 0.5));
    const double width = (lk1 - lk0) / panels;
    for (int j = 0; j < panels; ++j) panel_lnk(lk0 + j * width, lk0 + (j + 1) * width);
  }
  for (double lo = std::max(k1, kKMin); lo < k_max;) {
    double step = std::min(kPi / r, 0.5 * lo);  // half a window period, and at most 1/2 in ln k
    if (lo < kBaoMax) step = std::min(step, kPi / tf.sound_horizon_mpc_h);
    const double hi = std::min(lo + step, k_max);
    panel_k(lo, hi);
    lo = hi;
  }
  const double f = 1.0 / (2.0 * kPi * kPi);
  if (dsigma2_dlnr) *dsigma2_dlnr = ds2 * f;
  return s2 * f;
}

double HaloCosmology::sigma_exact(double r, double z) const {
  check_positive(r, "R");
  return std::sqrt(norm_ * sigma2_integrals(r, nullptr)) * growth_factor(z);
}

double HaloCosmology::dln_sigma_dln_r_exact(double r) const {
  check_positive(r, "R");
  double ds2 = 0;
  const double s2 = sigma2_integrals(r, &ds2);
  return 0.5 * ds2 / s2;
}

namespace {
// Cubic Hermite on the table: value (or slope) at ln R.
void hermite(const std::vector<double>& y, const std::vector<double>& m, double step, double t_global,
             double& value, double& slope) {
  int i = static_cast<int>(std::floor(t_global));
  if (i >= static_cast<int>(y.size()) - 1) i = static_cast<int>(y.size()) - 2;
  if (i < 0) i = 0;
  const double t = t_global - i, t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  value = h00 * y[i] + h10 * step * m[i] + h01 * y[i + 1] + h11 * step * m[i + 1];
  const double d00 = 6 * t2 - 6 * t, d10 = 3 * t2 - 4 * t + 1, d01 = -6 * t2 + 6 * t, d11 = 3 * t2 - 2 * t;
  slope = (d00 * y[i] + d01 * y[i + 1]) / step + d10 * m[i] + d11 * m[i + 1];
}
}  // namespace

namespace {
void check_radius(double r) {
  check_positive(r, "R (Mpc/h)");
  if (r < 1e-12 * (1 - 1e-12) || r > 1e3 * (1 + 1e-12)) invalid("R (Mpc/h)", r, "must be in [1e-12, 1e3] (halo mass ~1e-20 to 3.6e20 Msun/h)");
}
}  // namespace

double HaloCosmology::sigma(double r, double z) const {
  check_radius(r);
  if (!table_->log_r.empty()) {
    double v, s;
    spline_eval(table_->log_r, table_->log_sigma, table_->second, std::log10(r), v, s);
    return std::pow(10.0, v) * (z == 0 ? 1.0 : growth_factor(z));
  }
  const double lr = std::log(r);
  if (lr < kTableLnRMin || lr > kTableLnRMax) return sigma_exact(r, z);
  double v, s;
  hermite(table_->ln_sigma, table_->slope, table_->step, (lr - kTableLnRMin) / table_->step, v, s);
  return std::exp(v) * (z == 0 ? 1.0 : growth_factor(z));
}

double HaloCosmology::dln_sigma_dln_r(double r) const {
  check_radius(r);
  if (!table_->log_r.empty()) {
    double v, s;
    spline_eval(table_->log_r, table_->log_sigma, table_->second, std::log10(r), v, s);
    return s;
  }
  const double lr = std::log(r);
  if (lr < kTableLnRMin || lr > kTableLnRMax) return dln_sigma_dln_r_exact(r);
  double v, s;
  hermite(table_->ln_sigma, table_->slope, table_->step, (lr - kTableLnRMin) / table_->step, v, s);
  return s;
}

double HaloCosmology::radius_of_sigma_mpc_h(double sigma, double z) const {
  if (!std::isfinite(sigma) || sigma <= 0) invalid("sigma", sigma, "must be finite and > 0");
  const double s0 = sigma / growth_factor(z);
  if (!table_->inv_x.empty()) {
    if (std::log10(s0) < table_->inv_x.front() || std::log10(s0) > table_->inv_x.back())
      invalid("sigma", sigma, "is outside the sigma(R) table (R in [1e-12, 1e3] Mpc/h)");
    double v, s;
    spline_eval(table_->inv_x, table_->inv_y, table_->inv_m, std::log10(s0), v, s);
    return std::pow(10.0, v);
  }
  // Accurate mode: Newton on ln σ(ln R), monotonic.
  double lr = 0.0;
  for (int i = 0; i < 100; ++i) {
    const double r = std::exp(lr);
    const double step = (std::log(sigma_exact(r) / s0)) / dln_sigma_dln_r_exact(r);
    lr = std::clamp(lr - step, std::log(1e-12), std::log(1e3));
    if (std::abs(step) < 1e-12) break;
  }
  return std::exp(lr);
}

double HaloCosmology::lagrangian_radius_mpc_h(double m) const {
  check_positive(m, "halo mass (Msun/h)");
  return std::cbrt(3.0 * m / (4.0 * kPi * rho_m0_h2()));
}

double HaloCosmology::peak_height(double m, double z) const {
  return kDeltaCollapse / sigma_of_mass(m, z);
}

double HaloCosmology::density_threshold_h2(double z, const std::string& mdef) const {
  if (mdef == "200c") return 200.0 * rho_crit_h2(z);
  if (mdef == "500c") return 500.0 * rho_crit_h2(z);
  if (mdef == "200m") {
    const double a1 = 1.0 + z;
    check_redshift(z, "z");
    return 200.0 * rho_m0_h2() * a1 * a1 * a1;
  }
  if (mdef == "vir") {
    const double x = omega_m(z) - 1.0;
    return (18.0 * kPi * kPi + 82.0 * x - 39.0 * x * x) * rho_crit_h2(z);
  }
  core::fail(core::ErrorCode::kInvalidArgument, "mass definition '" + mdef + "': expected 200c, 500c, 200m or vir");
}

}  // namespace anacal::halo
