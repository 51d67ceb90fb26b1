#include "anacal/fit/nfw_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>

#include "anacal/analysis/model.h"
#include "anacal/core/error.h"
#include "nfw_shear_table.h"

namespace anacal::fit {
namespace {

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

void check_bins(const std::vector<double>& lo, const std::vector<double>& hi) {
  if (lo.size() != hi.size() || lo.empty())
    invalid("profile model: theta_lo and theta_hi must have the same non-zero length (got " + std::to_string(lo.size()) +
            " and " + std::to_string(hi.size()) + ")");
  for (std::size_t b = 0; b < lo.size(); ++b)
    if (!(std::isfinite(lo[b]) && std::isfinite(hi[b]) && lo[b] >= 0 && lo[b] < hi[b]))
      invalid("profile model: bin " + std::to_string(b) + " needs finite 0 <= theta_lo < theta_hi (got " +
              std::to_string(lo[b]) + ", " + std::to_string(hi[b]) + ")");
}

// g_T = γ_t/(1 − κ) = 2 κ_s G / (1 − 2 κ_s F) at u = ln θ − ln θ_s, from the table.
double g_t_at(const detail::NfwShearTable& table, double kappa_s, double u) {
  double f, g;
  table.evaluate(u, f, g);
  return 2.0 * kappa_s * g / (1.0 - 2.0 * kappa_s * f);
}

}  // namespace

NfwScaling::NfwScaling(double z_lens, double z_source, const cosmology::Cosmology& cosmology,
                       cosmology::ConstantSet constants)
    : z_lens_(z_lens), z_source_(z_source), constants_(constants) {
  if (!std::isfinite(z_lens) || z_lens <= 0 || !std::isfinite(z_source) || z_source <= z_lens)
    invalid("NFW model: need finite 0 < z_lens < z_source (got z_lens " + std::to_string(z_lens) + ", z_source " +
            std::to_string(z_source) + ")");
  const cosmology::LensingDistances d = cosmology::lensing_distances(cosmology, z_lens, z_source, constants);
  d_l_mpc_ = d.d_l_mpc;
  sigma_crit_ = d.sigma_crit_msun_mpc2;
  rho_crit_ = cosmology.critical_density(z_lens, constants);
  arcsec_rad_ = cosmology::constants(constants).arcsec;
}

// The same arithmetic as lensing::NfwHalo (docs/design/lensing.md §2.2–2.3), in the same order.
lensing::NfwLens NfwScaling::lens(double m200c, double c) const {
  if (!std::isfinite(m200c) || m200c <= 0 || !std::isfinite(c) || c <= 0)
    invalid("NFW model: M200c and c must be finite and > 0 (got " + std::to_string(m200c) + ", " + std::to_string(c) + ")");
  const double r200 = std::cbrt(3.0 * m200c / (4.0 * std::numbers::pi * 200.0 * rho_crit_));
  const double rs = r200 / c;
  const double m_c = std::log1p(c) - c / (1.0 + c);
  const double rho_s = 200.0 / 3.0 * rho_crit_ * c * c * c / m_c;
  return lensing::NfwLens(rs / d_l_mpc_ / arcsec_rad_, rho_s * rs / sigma_crit_);
}

AreaAverageNfwModel::AreaAverageNfwModel(NfwScaling scaling, std::vector<double> theta_lo,
                                         std::vector<double> theta_hi, int points_per_panel,
                                         double max_half_width_ratio)
    : scaling_(scaling), lo_(std::move(theta_lo)), hi_(std::move(theta_hi)) {
  check_bins(lo_, hi_);
  if (!(max_half_width_ratio > 0 && max_half_width_ratio < 1))
    invalid("profile model: max_half_width_ratio must be in (0, 1)");
  // The nodes are core/analysis' area-average grid (geometric sub-bins of edge ratio
  // (1 + q)/(1 − q), i.e. half-width ≤ q × centre, Gauss–Legendre points each); only the NFW
  // evaluation is the fit's own (the ~1e-14 table below instead of the ~1e-11 spline).
  const double max_ratio = (1 + max_half_width_ratio) / (1 - max_half_width_ratio);
  const analysis::ProfileModel grid = analysis::ProfileModel::area_average(lo_, hi_, {points_per_panel, max_ratio});
  start_.push_back(0);
  for (std::size_t b = 0; b < lo_.size(); ++b) {
    for (const analysis::ModelNode& node : grid.nodes(b)) {
      log_theta_.push_back(std::log(node.theta));
      weight_.push_back(node.weight);
    }
    start_.push_back(log_theta_.size());
  }
}

void AreaAverageNfwModel::predict(double log10_mass, double concentration, std::span<double> out) const {
  const lensing::NfwLens lens = scaling_.lens(std::pow(10.0, log10_mass), concentration);
  const detail::NfwShearTable& table = detail::NfwShearTable::get();
  const double ln_theta_s = std::log(lens.theta_s()), kappa_s = lens.kappa_s();
  for (std::size_t b = 0; b < lo_.size(); ++b) {
    double sum = 0;
    for (std::size_t k = start_[b]; k < start_[b + 1]; ++k)
      sum += weight_[k] * g_t_at(table, kappa_s, log_theta_[k] - ln_theta_s);
    out[b] = sum;
  }
}

GalaxyWeightedNfwModel::GalaxyWeightedNfwModel(NfwScaling scaling, std::vector<double> theta_lo,
                                               std::vector<double> theta_hi, std::span<const double> galaxy_theta,
                                               std::span<const double> galaxy_response)
    : scaling_(scaling) {
  check_bins(theta_lo, theta_hi);
  if (galaxy_theta.size() != galaxy_response.size())
    invalid("galaxy model: theta and response lists differ in length (" + std::to_string(galaxy_theta.size()) + " and " +
            std::to_string(galaxy_response.size()) + ")");
  start_.push_back(0);
  for (std::size_t b = 0; b < theta_lo.size(); ++b) {
    double sum_r = 0;
    const std::size_t first = log_theta_.size();
    for (std::size_t i = 0; i < galaxy_theta.size(); ++i) {
      if (galaxy_theta[i] >= theta_lo[b] && galaxy_theta[i] < theta_hi[b]) {
        if (!(galaxy_theta[i] > 0)) invalid("galaxy model: galaxy " + std::to_string(i) + " has theta <= 0");
        log_theta_.push_back(std::log(galaxy_theta[i]));
        weight_.push_back(galaxy_response[i]);
        sum_r += galaxy_response[i];
      }
    }
    if (log_theta_.size() == first || !(sum_r > 0))
      invalid("galaxy model: bin " + std::to_string(b) + " [" + std::to_string(theta_lo[b]) + ", " +
              std::to_string(theta_hi[b]) + ") has no galaxies or a response sum <= 0");
    for (std::size_t i = first; i < log_theta_.size(); ++i) weight_[i] /= sum_r;
    start_.push_back(log_theta_.size());
  }
}

void GalaxyWeightedNfwModel::predict(double log10_mass, double concentration, std::span<double> out) const {
  const lensing::NfwLens lens = scaling_.lens(std::pow(10.0, log10_mass), concentration);
  const detail::NfwShearTable& table = detail::NfwShearTable::get();
  const double ln_theta_s = std::log(lens.theta_s()), kappa_s = lens.kappa_s();
  for (std::size_t b = 0; b + 1 < start_.size(); ++b) {
    double sum = 0;
    for (std::size_t i = start_[b]; i < start_[b + 1]; ++i)
      sum += weight_[i] * g_t_at(table, kappa_s, log_theta_[i] - ln_theta_s);
    out[b] = sum;
  }
}

}  // namespace anacal::fit
