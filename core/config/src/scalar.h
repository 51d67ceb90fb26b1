#pragma once
// One configuration value as written by the user (a YAML scalar), and its conversion to the typed
// fields. Internal to core/config.
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace anacal::config::detail {

// YAML resolves a plain scalar's type from its text, but a quoted one is always a string; keeping
// the form lets `c0: "8.4"` be reported as a string where a number belongs.
struct ScalarValue {
  enum class Form { kNull, kPlain, kQuoted };
  Form form = Form::kNull;
  std::string text;
};

// A value of the wrong type or form; the message does not name the key (the caller adds it).
class ValueError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string describe(const ScalarValue& value);  // for messages: `the string "x"`, `null`, `abc`

long long parse_integer(const ScalarValue& value);
double parse_number(const ScalarValue& value);                    // finite only
std::optional<double> parse_optional_number(const ScalarValue& value);  // null / none = nullopt
std::string parse_text(const ScalarValue& value);                 // null = ""
std::string parse_choice(const ScalarValue& value, const std::vector<std::string>& choices);

// Shortest text that reads back to the same double (std::to_chars); .inf/.nan for non-finite.
std::string format_double(double value);
// A YAML double-quoted scalar that reads back to exactly `text`.
std::string double_quoted(std::string_view text);
// True for identifiers that are safe as plain YAML scalars and not resolved to null/bool/number.
bool is_plain_word(std::string_view text);

}  // namespace anacal::config::detail
