#include "anacal/fit/optimizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "anacal/core/error.h"

namespace anacal::fit {
namespace {

struct Simplex {
  std::vector<std::vector<double>> points;
  std::vector<double> cost;  // −ln p, +inf outside the support
};

double cost_of(const LogProbability& f, const std::vector<double>& x, int& evaluations) {
  ++evaluations;
  const double v = f(x);
  return std::isfinite(v) ? -v : std::numeric_limits<double>::infinity();
}

// One Nelder–Mead run from `start`; returns when converged or out of evaluations.
bool run(const LogProbability& f, std::vector<double>& best, double& best_cost, std::span<const double> step,
         const OptimizerOptions& o, int& evaluations) {
  const std::size_t n = best.size();
  Simplex s;
  s.points.push_back(best);
  s.cost.push_back(best_cost);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> p = best;
    p[i] += step[i];
    double c = cost_of(f, p, evaluations);
    if (!std::isfinite(c)) {  // the step left the support: try the other side
      p[i] = best[i] - step[i];
      c = cost_of(f, p, evaluations);
    }
    s.points.push_back(p);
    s.cost.push_back(c);
  }
  std::vector<std::size_t> idx(n + 1);
  std::vector<double> centroid(n), trial(n), trial2(n);
  bool converged = false;
  while (evaluations < o.max_evaluations) {
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return s.cost[a] < s.cost[b]; });
    const std::size_t lo = idx[0], hi = idx[n], second = idx[n - 1];
    double size = 0;
    for (std::size_t k = 1; k <= n; ++k)
      for (std::size_t d = 0; d < n; ++d)
        size = std::max(size, std::abs(s.points[idx[k]][d] - s.points[lo][d]) / std::abs(step[d]));
    const double spread = s.cost[hi] - s.cost[lo];
    if (size < o.x_tolerance && std::isfinite(spread) && spread <= o.f_tolerance * (1.0 + std::abs(s.cost[lo]))) {
      converged = true;
      break;
    }
    std::fill(centroid.begin(), centroid.end(), 0.0);
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t d = 0; d < n; ++d) centroid[d] += s.points[idx[k]][d] / static_cast<double>(n);
    auto along = [&](double t, std::vector<double>& out) {
      for (std::size_t d = 0; d < n; ++d) out[d] = centroid[d] + t * (s.points[hi][d] - centroid[d]);
    };
    along(-1.0, trial);
    const double c_reflect = cost_of(f, trial, evaluations);
    if (c_reflect < s.cost[lo]) {
      along(-2.0, trial2);
      const double c_expand = cost_of(f, trial2, evaluations);
      if (c_expand < c_reflect) {
        s.points[hi] = trial2;
        s.cost[hi] = c_expand;
      } else {
        s.points[hi] = trial;
        s.cost[hi] = c_reflect;
      }
      continue;
    }
    if (c_reflect < s.cost[second]) {
      s.points[hi] = trial;
      s.cost[hi] = c_reflect;
      continue;
    }
    // Contract outside (toward the reflected point) or inside (toward the worst).
    const bool outside = c_reflect < s.cost[hi];
    along(outside ? -0.5 : 0.5, trial2);
    const double c_contract = cost_of(f, trial2, evaluations);
    if (c_contract < (outside ? c_reflect : s.cost[hi])) {
      s.points[hi] = trial2;
      s.cost[hi] = c_contract;
      continue;
    }
    for (std::size_t k = 1; k <= n; ++k) {  // shrink toward the best
      std::vector<double>& p = s.points[idx[k]];
      for (std::size_t d = 0; d < n; ++d) p[d] = s.points[lo][d] + 0.5 * (p[d] - s.points[lo][d]);
      s.cost[idx[k]] = cost_of(f, p, evaluations);
    }
  }
  const std::size_t lo = static_cast<std::size_t>(std::min_element(s.cost.begin(), s.cost.end()) - s.cost.begin());
  best = s.points[lo];
  best_cost = s.cost[lo];
  return converged;
}

}  // namespace

OptimizerResult maximize_nelder_mead(const LogProbability& log_prob, std::span<const double> start,
                                     std::span<const double> initial_step, const OptimizerOptions& o) {
  if (start.size() != initial_step.size() || start.empty())
    core::fail(core::ErrorCode::kInvalidArgument, "optimizer: start and initial_step must have the same non-zero length");
  for (double s : initial_step)
    if (!(std::abs(s) > 0) || !std::isfinite(s))
      core::fail(core::ErrorCode::kInvalidArgument, "optimizer: initial steps must be finite and non-zero");
  OptimizerResult r;
  std::vector<double> best(start.begin(), start.end());
  double best_cost = cost_of(log_prob, best, r.evaluations);
  if (!std::isfinite(best_cost))
    core::fail(core::ErrorCode::kInvalidArgument, "optimizer: ln p at the start point is not finite");
  // Restart with steps shrunk by 10 each time: cheap insurance against a degenerate simplex.
  std::vector<double> step(initial_step.begin(), initial_step.end());
  for (int restart = 0; restart <= o.max_restarts; ++restart) {
    const double before = best_cost;
    r.converged = run(log_prob, best, best_cost, step, o, r.evaluations);
    if (r.evaluations >= o.max_evaluations) break;
    if (restart > 0 && before - best_cost <= o.f_tolerance * (1.0 + std::abs(best_cost))) break;
    for (double& s : step) s *= 0.1;
  }
  r.x = best;
  r.log_prob = -best_cost;
  return r;
}

}  // namespace anacal::fit
