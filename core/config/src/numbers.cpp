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

}  // namespace anacal::config
