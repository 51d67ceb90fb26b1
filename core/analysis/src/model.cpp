#include "anacal/analysis/model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "anacal/core/error.h"
#include "nfw_table.h"

namespace anacal::analysis {
namespace {

using core::ErrorCode;

constexpr double kMinTheta = 1e-6;  // arcsec; lenstronomy's floor, for the κ test at θ_lo = 0

std::string bin_text(std::size_t b, double lo, double hi) {
  std::ostringstream s;
  s.precision(8);
  s << "bin " << b << " [" << lo << ", " << hi << ") arcsec";
  return s.str();
}

}  // namespace

void ProfileModel::add_bin(double lo, double hi, const std::vector<ModelNode>& nodes) {
  const std::size_t b = lo_.size();
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo < 0 || !(hi > lo))
    core::fail(ErrorCode::kInvalidArgument, "profile model: " + bin_text(b, lo, hi) + " needs finite 0 <= lo < hi");
  double sum = 0;
  for (const ModelNode& n : nodes) {
    if (!std::isfinite(n.theta) || !(n.theta > 0) || !std::isfinite(n.weight))
      core::fail(ErrorCode::kInvalidArgument, "profile model: " + bin_text(b, lo, hi) + " has a node that is not finite with theta > 0");
    sum += n.weight;
  }
  if (!(sum > 0))
    core::fail(ErrorCode::kInvalidArgument, "profile model: the weights of " + bin_text(b, lo, hi) + " sum to " +
                                                std::to_string(sum) + " (must be > 0)");
  lo_.push_back(lo);
  hi_.push_back(hi);
  ln_lo_.push_back(std::log(std::max(lo, kMinTheta)));
  for (const ModelNode& n : nodes) {
    if (n.weight == 0) continue;
    theta_.push_back(n.theta);
    ln_theta_.push_back(std::log(n.theta));
    weight_.push_back(n.weight / sum);
  }
  start_.push_back(theta_.size());
}

ProfileModel ProfileModel::from_sums(const ProfileSums& sums, bool leave_out_empty) {
  ProfileModel m;
  m.kind_ = "galaxies";
  const ModelGrid& grid = sums.grid();
  const auto& w = sums.model_weights();
  for (std::size_t b = 0; b < sums.size(); ++b) {
    if (leave_out_empty && sums.bin(b).count == 0) continue;
    const double r = sums.bin(b).r_t.value();
    if (!(r > 0))
      core::fail(ErrorCode::kFailedPrecondition, "profile model: " + bin_text(b, grid.bins().lo(b), grid.bins().hi(b)) +
                                                     " has sum R_T = " + std::to_string(r) + " (no usable sources)");
    std::vector<ModelNode> nodes;
    for (std::size_t k = grid.bin_begin(b); k < grid.bin_end(b); ++k) nodes.push_back({grid.theta()[k], w[k].value() / r});
    // Normalise by Σ R_T itself (Σ_k W_k equals it up to rounding of ℓ_k).
    m.lo_.push_back(grid.bins().lo(b));
    m.hi_.push_back(grid.bins().hi(b));
    m.ln_lo_.push_back(std::log(std::max(grid.bins().lo(b), kMinTheta)));
    for (const ModelNode& n : nodes) {
      if (n.weight == 0) continue;
      m.theta_.push_back(n.theta);
      m.ln_theta_.push_back(std::log(n.theta));
      m.weight_.push_back(n.weight);
    }
    m.start_.push_back(m.theta_.size());
  }
  return m;
}

ProfileModel ProfileModel::area_average(const RadialBins& bins, const ModelGridOptions& options) {
  const ModelGrid grid(bins, options);
  const std::vector<double> w = grid.area_weights();
  ProfileModel m;
  m.kind_ = "area-average";
  for (std::size_t b = 0; b < bins.size(); ++b) {
    std::vector<ModelNode> nodes;
    for (std::size_t k = grid.bin_begin(b); k < grid.bin_end(b); ++k) nodes.push_back({grid.theta()[k], w[k]});
    m.add_bin(bins.lo(b), bins.hi(b), nodes);
  }
  return m;
}

ProfileModel ProfileModel::area_average(const std::vector<double>& lo, const std::vector<double>& hi,
                                        const ModelGridOptions& options) {
  if (lo.size() != hi.size() || lo.empty())
    core::fail(ErrorCode::kInvalidArgument, "profile model: theta_lo and theta_hi must have the same non-zero length");
  ProfileModel m;
  m.kind_ = "area-average";
  for (std::size_t b = 0; b < lo.size(); ++b) {
    if (!std::isfinite(lo[b]) || !std::isfinite(hi[b]) || lo[b] < 0 || !(hi[b] > lo[b]))
      core::fail(ErrorCode::kInvalidArgument, "profile model: " + bin_text(b, lo[b], hi[b]) + " needs finite 0 <= lo < hi");
    const ModelGrid grid(RadialBins({lo[b], hi[b]}), options);
    const std::vector<double> w = grid.area_weights();
    std::vector<ModelNode> nodes;
    for (std::size_t k = 0; k < grid.num_nodes(); ++k) nodes.push_back({grid.theta()[k], w[k]});
    m.add_bin(lo[b], hi[b], nodes);
  }
  return m;
}

ProfileModel ProfileModel::from_nodes(std::vector<double> lo, std::vector<double> hi,
                                      const std::vector<std::vector<ModelNode>>& nodes, std::string kind) {
  if (lo.size() != hi.size() || lo.size() != nodes.size() || lo.empty())
    core::fail(ErrorCode::kInvalidArgument, "profile model: bin edges and node lists must have the same non-zero length");
  ProfileModel m;
  m.kind_ = std::move(kind);
  for (std::size_t b = 0; b < lo.size(); ++b) m.add_bin(lo[b], hi[b], nodes[b]);
  return m;
}

std::vector<ModelNode> ProfileModel::nodes(std::size_t b) const {
  std::vector<ModelNode> out;
  for (std::size_t k = start_[b]; k < start_[b + 1]; ++k) out.push_back({theta_[k], weight_[k]});
  return out;
}

std::vector<std::size_t> ProfileModel::bins_within(double min_arcsec, double max_arcsec) const {
  std::vector<std::size_t> out;
  // A relative slack so that an edge converted from Mpc does not miss its own bin.
  for (std::size_t b = 0; b < lo_.size(); ++b)
    if (lo_[b] >= min_arcsec * (1 - 1e-12) && hi_[b] <= max_arcsec * (1 + 1e-12)) out.push_back(b);
  return out;
}

std::vector<std::size_t> ProfileModel::bins_within_mpc(double min_mpc, double max_mpc, double z_lens,
                                                       const cosmology::Cosmology& cosmology,
                                                       cosmology::ConstantSet constants) const {
  if (!std::isfinite(z_lens) || !(z_lens > 0))
    core::fail(ErrorCode::kInvalidArgument, "scale cuts in Mpc need z_lens > 0 (got " + std::to_string(z_lens) + ")");
  const double per_mpc = cosmology.mpc_to_arcsec(1.0, z_lens, constants);
  return bins_within(min_mpc * per_mpc, std::isinf(max_mpc) ? max_mpc : max_mpc * per_mpc);
}

ProfileModel ProfileModel::subset(const std::vector<std::size_t>& bins) const {
  if (bins.empty()) core::fail(ErrorCode::kInvalidArgument, "profile model: the scale cuts leave no bins");
  ProfileModel m;
  m.kind_ = kind_;
  for (std::size_t b : bins) {
    if (b >= lo_.size())
      core::fail(ErrorCode::kInvalidArgument, "profile model: bin " + std::to_string(b) + " does not exist (" +
                                                  std::to_string(lo_.size()) + " bins)");
    m.lo_.push_back(lo_[b]);
    m.hi_.push_back(hi_[b]);
    m.ln_lo_.push_back(ln_lo_[b]);
    for (std::size_t k = start_[b]; k < start_[b + 1]; ++k) {
      m.theta_.push_back(theta_[k]);
      m.ln_theta_.push_back(ln_theta_[k]);
      m.weight_.push_back(weight_[k]);
    }
    m.start_.push_back(m.theta_.size());
  }
  return m;
}

void ProfileModel::check_out(std::span<double> out) const {
  if (out.size() != lo_.size())
    core::fail(ErrorCode::kInvalidArgument, "profile model: output has " + std::to_string(out.size()) + " entries for " +
                                                std::to_string(lo_.size()) + " bins");
}

void ProfileModel::predict(double theta_s, double kappa_s, std::span<double> out) const {
  check_out(out);
  const detail::NfwSplineTable& table = detail::NfwSplineTable::get();
  const double ln_ts = std::log(theta_s), inv_ts = 1.0 / theta_s, two_ks = 2.0 * kappa_s;
  const double* th = theta_.data();
  const double* lt = ln_theta_.data();
  const double* w = weight_.data();
  for (std::size_t b = 0; b < lo_.size(); ++b) {
    // κ falls with θ, so κ(θ_lo) >= 1 means the κ = 1 pole of g_T lies inside (or inside of) the bin.
    {
      const double x = std::max(lo_[b], kMinTheta) * inv_ts;
      double f, a;
      table.eval(ln_lo_[b] - ln_ts, x, f, a);
      if (!(two_ks * f < (1.0 + x) * (1.0 + x))) {
        out[b] = std::nan("");
        continue;
      }
    }
    double sum = 0;
    for (std::size_t k = start_[b]; k < start_[b + 1]; ++k) {
      const double x = th[k] * inv_ts;
      double f, a;
      table.eval(lt[k] - ln_ts, x, f, a);
      const double s = (1.0 + x) * (1.0 + x);
      sum += w[k] * (two_ks * a / (s - two_ks * f));
    }
    out[b] = sum;
  }
}

void ProfileModel::predict(const lensing::NfwLens& lens, std::span<double> out) const {
  predict(lens.theta_s(), lens.kappa_s(), out);
}

std::vector<double> ProfileModel::predict(const lensing::NfwLens& lens) const {
  std::vector<double> out(lo_.size());
  predict(lens, out);
  return out;
}

void ProfileModel::predict_exact(const lensing::NfwLens& lens, std::span<double> out) const {
  check_out(out);
  for (std::size_t b = 0; b < lo_.size(); ++b) {
    if (!(lens.kappa(lo_[b]) < 1.0)) {
      out[b] = std::nan("");
      continue;
    }
    double sum = 0;
    for (std::size_t k = start_[b]; k < start_[b + 1]; ++k) sum += weight_[k] * lens.radial(theta_[k]).g_t;
    out[b] = sum;
  }
}

std::vector<double> ProfileModel::predict(const std::function<double(double)>& g_t) const {
  std::vector<double> out(lo_.size());
  for (std::size_t b = 0; b < lo_.size(); ++b) {
    double sum = 0;
    for (std::size_t k = start_[b]; k < start_[b + 1]; ++k) sum += weight_[k] * g_t(theta_[k]);
    out[b] = sum;
  }
  return out;
}

}  // namespace anacal::analysis
