#include "anacal/config/numbers.h"

#include <cmath>

#include "anacal/core/error.h"
#include "scalar.h"

namespace anacal::config {

std::string rule_text(NumberRule rule) {
  switch (rule) {
    case NumberRule::kPositive: return "> 0";
    case NumberRule::kNonNegative: return ">= 0";
    case NumberRule::kFinite: break;
  }
  return "a finite number";
}

std::string number_problem(double value, NumberRule rule) {
  const std::string got = ", got " + detail::format_double(value);
  if (!std::isfinite(value)) return "must be a finite number" + got;
  if (std::fpclassify(value) == FP_SUBNORMAL) return "must be a normal number (not subnormal)" + got;
  if (rule == NumberRule::kPositive && !(value > 0)) return "must be > 0" + got;
  if (rule == NumberRule::kNonNegative && value < 0) return "must be >= 0" + got;
  return {};
}

void require_number(const std::string& name, double value, NumberRule rule) {
  const std::string problem = number_problem(value, rule);
  if (!problem.empty()) core::fail(core::ErrorCode::kInvalidArgument, name + ": " + problem);
}

namespace {

// Bounds as written in the option's help: 100000, not 1e+05.
std::string bound_text(double bound) {
  if (bound == std::trunc(bound) && std::fabs(bound) < 1e15) return std::to_string(static_cast<long long>(bound));
  return detail::format_double(bound);
}

}  // namespace

std::string range_text(double lo, double hi) { return "in [" + bound_text(lo) + ", " + bound_text(hi) + "]"; }

std::string number_problem(double value, double lo, double hi) {
  if (std::string problem = number_problem(value, NumberRule::kFinite); !problem.empty()) return problem;
  if (value < lo || value > hi) return "must be " + range_text(lo, hi) + ", got " + detail::format_double(value);
  return {};
}

void require_number(const std::string& name, double value, double lo, double hi) {
  const std::string problem = number_problem(value, lo, hi);
  if (!problem.empty()) core::fail(core::ErrorCode::kInvalidArgument, name + ": " + problem);
}

}  // namespace anacal::config
