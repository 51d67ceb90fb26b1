#include "anacal/halo/sigma_table.h"

#include <algorithm>
#include <cmath>

#include "checks.h"
#include "colossus_sigma.h"
#include "spline.h"

namespace anacal::halo {
namespace {

using detail::check_positive;
using detail::invalid;

// σ table: ln R nodes on [ln 1e-3, ln 1e3] Mpc/h.
constexpr double kTableLnRMin = -6.907755278982137, kTableLnRMax = 6.907755278982137;
constexpr int kTableNodes = 281;

// colossus' σ table nodes: 19 values of log10 R, dense towards R_max = 1e3 Mpc/h
// (log R = 3 − 10^{u} + 1, u uniform on [0, log10(16)]).
std::vector<double> colossus_sigma_nodes() {
  const double max_loglog = std::log10(16.0);
  std::vector<double> out;
  for (int i = 18; i >= 0; --i) out.push_back(3.0 - std::pow(10.0, i * max_loglog / 18.0) + 1.0);
  return out;
}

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

void check_radius(double r) {
  check_positive(r, "R (Mpc/h)");
  if (r < 1e-12 * (1 - 1e-12) || r > 1e3 * (1 + 1e-12)) invalid("R (Mpc/h)", r, "must be in [1e-12, 1e3] (halo mass ~1e-20 to 3.6e20 Msun/h)");
}

}  // namespace

SigmaTable::SigmaTable(const HaloCosmologyParams& p, std::shared_ptr<const LinearPowerSpectrum> power,
                       std::shared_ptr<const GrowthFactor> growth)
    : power_(std::move(power)), growth_(std::move(growth)) {
  validate(p);
  if (!power_ || !growth_) core::fail(core::ErrorCode::kInvalidArgument, "SigmaTable: null power spectrum or growth factor");
  const double norm = power_->norm();
  if (p.sigma_interpolation == SigmaInterpolation::kColossusSpline) {
    log_r_ = colossus_sigma_nodes();
    // Node values as colossus computes them: its quad over its P(k) spline (times the norm).
    const LinearPowerSpectrum& pk = *power_;
    for (double lr : log_r_)
      log_sigma_.push_back(std::log10(detail::colossus_sigma(std::pow(10.0, lr), [&](double k) { return norm * pk.colossus_table_shape(k); })));
    second_ = detail::not_a_knot_second_derivatives(log_r_, log_sigma_);
    // colossus inverts σ(R) with a second spline through the same nodes, log10 R(log10 σ).
    inv_x_.assign(log_sigma_.rbegin(), log_sigma_.rend());
    inv_y_.assign(log_r_.rbegin(), log_r_.rend());
    inv_m_ = detail::not_a_knot_second_derivatives(inv_x_, inv_y_);
    return;
  }
  step_ = (kTableLnRMax - kTableLnRMin) / (kTableNodes - 1);
  ln_sigma_.resize(kTableNodes);
  slope_.resize(kTableNodes);
  for (int i = 0; i < kTableNodes; ++i) {
    double ds2 = 0;
    const double s2 = norm * power_->sigma2_unnormalised(std::exp(kTableLnRMin + i * step_), &ds2);
    ln_sigma_[i] = 0.5 * std::log(s2);
    slope_[i] = 0.5 * norm * ds2 / s2;
  }
}

double SigmaTable::sigma_exact(double r, double z) const {
  check_positive(r, "R");
  return std::sqrt(power_->norm() * power_->sigma2_unnormalised(r, nullptr)) * growth_->growth_factor(z);
}

double SigmaTable::dln_sigma_dln_r_exact(double r) const {
  check_positive(r, "R");
  double ds2 = 0;
  const double s2 = power_->sigma2_unnormalised(r, &ds2);
  return 0.5 * ds2 / s2;
}

double SigmaTable::sigma(double r, double z) const {
  check_radius(r);
  if (!log_r_.empty()) {
    double v, s;
    detail::spline_eval(log_r_, log_sigma_, second_, std::log10(r), v, s);
    return std::pow(10.0, v) * (z == 0 ? 1.0 : growth_->growth_factor(z));
  }
  const double lr = std::log(r);
  if (lr < kTableLnRMin || lr > kTableLnRMax) return sigma_exact(r, z);
  double v, s;
  hermite(ln_sigma_, slope_, step_, (lr - kTableLnRMin) / step_, v, s);
  return std::exp(v) * (z == 0 ? 1.0 : growth_->growth_factor(z));
}

double SigmaTable::dln_sigma_dln_r(double r) const {
  check_radius(r);
  if (!log_r_.empty()) {
    double v, s;
    detail::spline_eval(log_r_, log_sigma_, second_, std::log10(r), v, s);
    return s;
  }
  const double lr = std::log(r);
  if (lr < kTableLnRMin || lr > kTableLnRMax) return dln_sigma_dln_r_exact(r);
  double v, s;
  hermite(ln_sigma_, slope_, step_, (lr - kTableLnRMin) / step_, v, s);
  return s;
}

double SigmaTable::radius_of_sigma_mpc_h(double sigma, double z) const {
  if (!std::isfinite(sigma) || sigma <= 0) invalid("sigma", sigma, "must be finite and > 0");
  const double s0 = sigma / growth_->growth_factor(z);
  if (!inv_x_.empty()) {
    if (std::log10(s0) < inv_x_.front() || std::log10(s0) > inv_x_.back())
      invalid("sigma", sigma, "is outside the sigma(R) table (R in [1e-12, 1e3] Mpc/h)");
    double v, s;
    detail::spline_eval(inv_x_, inv_y_, inv_m_, std::log10(s0), v, s);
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

}  // namespace anacal::halo
