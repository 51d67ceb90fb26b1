#pragma once
// The per-bin forward model of a tangential-shear profile (docs/design/lensing.md §8.1), built for a sampler
// that calls it ~1e5–1e6 times:
//   ⟨g_T^model⟩_b = Σ_{i∈b} R_T,i g_T(θ_i) / Σ_{i∈b} R_T,i      (from_sums: the galaxies)
//   ⟨g_T^model⟩_b = ∫_b θ g_T dθ / ∫_b θ dθ                       (area_average: no galaxies)
// Both are fixed nodes θ_k with weights W_k (sum 1 per bin; ModelGrid explains them), so a
// prediction is Σ_k W_k g_T(θ_k). For NFW the nodes' ln θ are kept, and F, g come from a cubic
// spline table in ln(θ/θ_s): no logarithm, arctangent or square root per node.
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "anacal/analysis/bins.h"
#include "anacal/analysis/model_grid.h"
#include "anacal/analysis/profile_sums.h"
#include "anacal/lensing/nfw.h"

namespace anacal::analysis {

struct ModelNode {
  double theta = 0;   // arcsec
  double weight = 0;  // normalised within its bin
};

class ProfileModel {
 public:
  // From stacked sums: kFailedPrecondition for a bin with Σ R_T <= 0 (naming it). Nodes of
  // empty sub-bins are dropped; with leave_out_empty, so are bins with no sources (the model
  // then has the profile's non-empty bins, as the fits take them).
  static ProfileModel from_sums(const ProfileSums& sums, bool leave_out_empty = false);
  static ProfileModel area_average(const RadialBins& bins, const ModelGridOptions& grid = {});
  // The same for bins given by their edges, not necessarily contiguous (e.g. the theta_lo and
  // theta_hi columns of a profile file); kInvalidArgument for unequal lengths or lo >= hi.
  static ProfileModel area_average(const std::vector<double>& theta_lo, const std::vector<double>& theta_hi,
                                   const ModelGridOptions& grid = {});
  // Explicit nodes per bin (e.g. read from a model file); weights are renormalised per bin
  // (kInvalidArgument if a bin's weights sum to <= 0, a node is not finite or > 0, or sizes differ).
  static ProfileModel from_nodes(std::vector<double> theta_lo, std::vector<double> theta_hi,
                                 const std::vector<std::vector<ModelNode>>& nodes, std::string kind = "nodes");

  std::size_t num_bins() const { return lo_.size(); }
  double theta_lo(std::size_t b) const { return lo_[b]; }
  double theta_hi(std::size_t b) const { return hi_[b]; }
  const std::string& kind() const { return kind_; }  // "galaxies", "area-average" or "nodes"
  std::vector<ModelNode> nodes(std::size_t b) const;

  // Scale cuts: the bins lying entirely within [min, max] (theta_lo >= min, theta_hi <= max;
  // arcsec, 1e-12 relative slack), in order. E.g. 0.2 Mpc at z = 0.25 (49.5″) keeps the paper's
  // bins from [79, 111) on.
  std::vector<std::size_t> bins_within(double min_arcsec, double max_arcsec) const;
  // The same with physical Mpc at z_lens (D_A of the cosmology; kInvalidArgument for z_lens <= 0).
  std::vector<std::size_t> bins_within_mpc(double min_mpc, double max_mpc, double z_lens,
                                           const cosmology::Cosmology& cosmology = cosmology::Cosmology::planck18(),
                                           cosmology::ConstantSet constants = cosmology::ConstantSet::kLenstronomy) const;
  // A model of the listed bins only (kInvalidArgument for an index out of range or none).
  ProfileModel subset(const std::vector<std::size_t>& bins) const;

  // NFW g_T, fast path (spline table, ~1e-9 relative of the exact functions). out.size() ==
  // num_bins() (kInvalidArgument otherwise). Thread-safe (const, no shared mutable state).
  // A bin with κ(θ_lo) >= 1 gets NaN: g_T = γ_T/(1 − κ) has its pole in or inside the bin, where
  // no bin average (nor the weak-lensing estimator) means anything; a sampler should reject it.
  void predict(const lensing::NfwLens& lens, std::span<double> out) const;
  // The same without NfwLens validation: θ_s > 0 and κ_s > 0 are the caller's promise.
  void predict(double theta_s, double kappa_s, std::span<double> out) const;
  std::vector<double> predict(const lensing::NfwLens& lens) const;
  // NFW with the exact lensing::NfwLens::radial at every node (reference for tests).
  void predict_exact(const lensing::NfwLens& lens, std::span<double> out) const;
  // Any profile g_T(θ).
  std::vector<double> predict(const std::function<double(double theta)>& g_t) const;

 private:
  void check_out(std::span<double> out) const;
  void add_bin(double lo, double hi, const std::vector<ModelNode>& nodes);
  std::string kind_;
  std::vector<double> lo_, hi_, ln_lo_;
  std::vector<std::size_t> start_{0};  // bin b owns nodes [start_[b], start_[b + 1])
  std::vector<double> theta_, ln_theta_, weight_;
};

}  // namespace anacal::analysis
