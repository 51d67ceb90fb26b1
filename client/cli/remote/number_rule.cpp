#include "remote/number_rule.h"

#include <cstdlib>
#include <functional>

namespace anacal::cli {
namespace {

// `check` runs on the option's text when it is a number (strtod reads all of it); other text is
// left to CLI11's conversion (a usage error, exit 2).
CLI::Validator numeric_check(std::function<void(double)> check, const std::string& description) {
  return CLI::Validator(
      [check](std::string& text) {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) return std::string();  // CLI11's conversion error
        check(value);
        return std::string();
      },
      description);
}

}  // namespace

CLI::Validator number_rule(const std::string& option, config::NumberRule rule) {
  return numeric_check([option, rule](double value) { config::require_number(option, value, rule); },
                       config::rule_text(rule));
}

CLI::Validator number_rule(const std::string& option, double lo, double hi) {
  return numeric_check([option, lo, hi](double value) { config::require_number(option, value, lo, hi); },
                       config::range_text(lo, hi));
}

}  // namespace anacal::cli
