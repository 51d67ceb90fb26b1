#pragma once
// The one rule for numbers users give, in settings (YAML, --set) and in CLI options alike: a value
// must be finite and not subnormal (a denormal such as 1e-320 is an underflow or a typo, never a
// meaningful scale or variance), and obey its sign rule: where a positive value is needed, 0 and
// negative values are refused (0 never means "not given").
#include <string>

namespace anacal::config {

enum class NumberRule { kFinite, kNonNegative, kPositive };

// "a finite number", ">= 0", "> 0" (each also finite and not subnormal).
std::string rule_text(NumberRule rule);

// Empty when `value` obeys `rule` (and is finite and not subnormal), else what is wrong, e.g.
// "must be > 0, got 0" or "must be a normal number (not subnormal), got 1e-320".
std::string number_problem(double value, NumberRule rule);

// kInvalidArgument "NAME: must be > 0, got 0" naming the option or key, unless `value` obeys `rule`.
void require_number(const std::string& name, double value, NumberRule rule);

// The same rule with bounds: finite, not subnormal and lo <= value <= hi; else e.g.
// "must be in [64, 20000], got 10".
std::string range_text(double lo, double hi);
std::string number_problem(double value, double lo, double hi);
void require_number(const std::string& name, double value, double lo, double hi);

}  // namespace anacal::config
