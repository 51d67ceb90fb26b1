#pragma once
// Fixed quadrature nodes for the forward model (docs/design/lensing.md §8.1). Each radial bin is split into
// geometric sub-bins (outer/inner edge ratio <= max_subbin_ratio) holding n Gauss–Legendre nodes
// each. A galaxy at θ adds R_T ℓ_k(θ) to node k of its sub-bin (ℓ_k the Lagrange basis of those
// nodes), so Σ_k W_k g(θ_k) = Σ_i R_i p(θ_i), with p the degree n−1 interpolant of g: exact for
// polynomials, and for NFW g_T within ~1e-9 of the per-galaxy sum. The weights are linear in the
// sources, hence mergeable sums (and valid for negative responses). The same nodes with
// Gauss–Legendre weights θ_k w_k give the area average over each annulus.
#include <cstddef>
#include <vector>

#include "anacal/analysis/bins.h"

namespace anacal::analysis {

struct ModelGridOptions {
  int nodes_per_subbin = 8;        // 1..32
  double max_subbin_ratio = 1.6;   // > 1; smaller = more sub-bins
  friend bool operator==(const ModelGridOptions&, const ModelGridOptions&) = default;
};

class ModelGrid {
 public:
  // kInvalidArgument for options out of range.
  ModelGrid(const RadialBins& bins, const ModelGridOptions& options = {});

  const RadialBins& bins() const { return bins_; }
  const ModelGridOptions& options() const { return options_; }
  std::size_t num_nodes() const { return theta_.size(); }
  const std::vector<double>& theta() const { return theta_; }  // all nodes, bin by bin
  std::size_t bin_begin(std::size_t b) const { return bin_node_[b]; }
  std::size_t bin_end(std::size_t b) const { return bin_node_[b + 1]; }
  std::size_t num_subbins(std::size_t b) const { return bin_sub_[b + 1] - bin_sub_[b]; }

  // For θ inside bin b: writes the n Lagrange weights ℓ_k(θ) to `weights` and returns the index
  // of the first node they belong to.
  std::size_t lagrange(std::size_t b, double theta, double* weights) const;
  // ∫ θ ℓ dθ-type area weights: node k gets its share of ∫_bin θ g dθ / ∫_bin θ dθ (sum 1 per bin).
  std::vector<double> area_weights() const;

 private:
  RadialBins bins_;
  ModelGridOptions options_;
  std::vector<double> sub_edges_;  // per bin: num_subbins + 1 edges, concatenated
  std::vector<std::size_t> bin_sub_;  // bin b owns sub-bins [bin_sub_[b], bin_sub_[b + 1])
  std::vector<std::size_t> bin_node_;
  std::vector<double> theta_;
  std::vector<double> gl_x_, gl_w_;  // Gauss–Legendre nodes and weights on [−1, 1]
  std::vector<double> lagrange_den_;  // 1 / Π_{j≠k} (t_k − t_j)
};

}  // namespace anacal::analysis
