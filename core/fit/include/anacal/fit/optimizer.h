#pragma once
// A derivative-free maximiser of ln p for the few parameters of a mass fit: Nelder–Mead with the
// standard coefficients (reflection 1, expansion 2, contraction ½, shrink ½), restarted from its
// own best point until a restart no longer improves, which guards against a collapsed simplex.
// Points outside the support (ln p = -inf) are simply worse than any inside.
#include <span>
#include <vector>

#include "anacal/fit/ensemble_sampler.h"

namespace anacal::fit {

struct OptimizerOptions {
  int max_evaluations = 4000;
  double x_tolerance = 1e-10;   // simplex size, per parameter in units of `initial_step`
  double f_tolerance = 1e-12;   // spread of ln p over the simplex
  int max_restarts = 5;
};

struct OptimizerResult {
  std::vector<double> x;      // the maximum found
  double log_prob = 0;        // ln p there
  int evaluations = 0;
  bool converged = false;     // both tolerances met before max_evaluations
};

// kInvalidArgument if start and initial_step differ in length or ln p(start) is not finite.
OptimizerResult maximize_nelder_mead(const LogProbability& log_prob, std::span<const double> start,
                                     std::span<const double> initial_step, const OptimizerOptions& options = {});

}  // namespace anacal::fit
