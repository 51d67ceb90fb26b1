#include "anacal/analysis/model_grid.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "anacal/core/error.h"
#include "anacal/cosmology/integrate.h"

namespace anacal::analysis {

ModelGrid::ModelGrid(const RadialBins& bins, const ModelGridOptions& options) : bins_(bins), options_(options) {
  const int n = options.nodes_per_subbin;
  if (n < 1 || n > 32)
    core::fail(core::ErrorCode::kInvalidArgument, "profile model: nodes per sub-bin must be in [1, 32] (got " + std::to_string(n) + ")");
  if (!std::isfinite(options.max_subbin_ratio) || !(options.max_subbin_ratio > 1.0) || options.max_subbin_ratio > 1e6)
    core::fail(core::ErrorCode::kInvalidArgument, "profile model: the sub-bin edge ratio must be > 1");
  const cosmology::GaussLegendreRule& rule = cosmology::gauss_legendre(n);
  gl_x_ = rule.nodes;
  gl_w_ = rule.weights;
  lagrange_den_.resize(n);
  for (int k = 0; k < n; ++k) {
    double d = 1.0;
    for (int j = 0; j < n; ++j)
      if (j != k) d *= gl_x_[k] - gl_x_[j];
    lagrange_den_[k] = 1.0 / d;
  }
  const double log_ratio = std::log(options.max_subbin_ratio);
  bin_sub_.push_back(0);
  bin_node_.push_back(0);
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const double lo = bins.lo(b), hi = bins.hi(b);
    std::vector<double> e;
    if (lo > 0) {
      const int m = std::max(1, static_cast<int>(std::ceil(std::log(hi / lo) / log_ratio - 1e-9)));
      for (int i = 0; i <= m; ++i) e.push_back(i == 0 ? lo : i == m ? hi : lo * std::pow(hi / lo, double(i) / m));
    } else {
      // A bin from the centre: one inner sub-bin [0, hi r^-6], geometric above it.
      constexpr int kInner = 6;
      e.push_back(0.0);
      for (int i = kInner; i >= 0; --i) e.push_back(i == 0 ? hi : hi * std::pow(options.max_subbin_ratio, -i));
    }
    for (std::size_t s = 0; s + 1 < e.size(); ++s) {
      const double c = 0.5 * (e[s] + e[s + 1]), h = 0.5 * (e[s + 1] - e[s]);
      for (int k = 0; k < n; ++k) theta_.push_back(c + h * gl_x_[k]);
    }
    // Sub-bin edges are stored with their bin's closing edge; lookups stay within the bin.
    sub_edges_.insert(sub_edges_.end(), e.begin(), e.end());
    bin_sub_.push_back(bin_sub_.back() + e.size() - 1);
    bin_node_.push_back(theta_.size());
  }
}

std::size_t ModelGrid::lagrange(std::size_t b, double theta, double* weights) const {
  // Sub-bin edges of bin b start at offset bin_sub_[b] + b (each bin stores one extra edge).
  const double* e = sub_edges_.data() + bin_sub_[b] + b;
  const std::size_t ns = bin_sub_[b + 1] - bin_sub_[b];
  std::size_t s = static_cast<std::size_t>(std::upper_bound(e + 1, e + ns, theta) - (e + 1));
  s = std::min(s, ns - 1);
  const double c = 0.5 * (e[s] + e[s + 1]), h = 0.5 * (e[s + 1] - e[s]);
  const double t = (theta - c) / h;
  const int n = options_.nodes_per_subbin;
  for (int k = 0; k < n; ++k) {
    double p = lagrange_den_[k];
    for (int j = 0; j < n; ++j)
      if (j != k) p *= t - gl_x_[j];
    weights[k] = p;
  }
  return bin_node_[b] + s * n;
}

std::vector<double> ModelGrid::area_weights() const {
  std::vector<double> w(theta_.size());
  const int n = options_.nodes_per_subbin;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    const double* e = sub_edges_.data() + bin_sub_[b] + b;
    const double area = 0.5 * (bins_.hi(b) * bins_.hi(b) - bins_.lo(b) * bins_.lo(b));  // ∫ θ dθ
    for (std::size_t s = 0; s < num_subbins(b); ++s) {
      const double h = 0.5 * (e[s + 1] - e[s]);
      for (int k = 0; k < n; ++k) {
        const std::size_t i = bin_node_[b] + s * n + k;
        w[i] = h * gl_w_[k] * theta_[i] / area;
      }
    }
  }
  return w;
}

}  // namespace anacal::analysis
