#include "scalar.h"

#include "anacal/config/numbers.h"
#include "anacal/core/number_text.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <system_error>

namespace anacal::config::detail {
namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

// YAML's spellings of infinity and not-a-number, which must be rejected with a clear message
// rather than as "not a number".
bool is_non_finite_spelling(std::string_view text) {
  std::string t = lower(text);
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.erase(0, 1);
  return t == ".inf" || t == "inf" || t == "infinity" || t == ".nan" || t == "nan";
}

bool is_none(std::string_view text) { return lower(text) == "none"; }

std::string_view strip_plus(std::string_view text) {
  if (text.size() > 1 && text[0] == '+' && text[1] != '-' && text[1] != '+') text.remove_prefix(1);
  return text;
}

void require_plain(const ScalarValue& value, std::string_view expected) {
  if (value.form == ScalarValue::Form::kNull) throw ValueError("requires " + std::string(expected) + ", got null");
  if (value.form == ScalarValue::Form::kQuoted)
    throw ValueError("expects " + std::string(expected) + ", got " + describe(value) + " (remove the quotes)");
}

}  // namespace

std::string describe(const ScalarValue& value) {
  switch (value.form) {
    case ScalarValue::Form::kNull:
      return "null";
    case ScalarValue::Form::kQuoted:
      return "the string " + double_quoted(value.text);
    case ScalarValue::Form::kPlain:
      break;
  }
  return value.text;
}

long long parse_integer(const ScalarValue& value) {
  require_plain(value, "an integer");
  std::string_view text = strip_plus(value.text);
  long long result = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), result);
  if (ec == std::errc::result_out_of_range) throw ValueError("integer " + value.text + " is out of range");
  if (ec != std::errc() || end != text.data() + text.size()) {
    double as_double = 0.0;
    auto [dend, dec] = std::from_chars(text.data(), text.data() + text.size(), as_double);
    if (dec == std::errc() && dend == text.data() + text.size())
      throw ValueError("expects an integer (no decimal point or exponent), got " + value.text);
    throw ValueError("expects an integer, got " + describe(value));
  }
  return result;
}

namespace {

double parse_finite(const ScalarValue& value, bool or_null) {
  if (is_non_finite_spelling(value.text)) throw ValueError("must be a finite number, got " + value.text);
  std::string_view text = strip_plus(value.text);
  double result = 0.0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), result);
  if (ec == std::errc::result_out_of_range) {
    // Too small (an underflow to a subnormal or 0) falls under the shared rule; too large is not finite.
    const std::string copy(text);
    if (std::fabs(std::strtod(copy.c_str(), nullptr)) < 1.0)
      throw ValueError("must be a normal number (not subnormal), got " + value.text);
    throw ValueError("number " + value.text + " is not representable as a finite double");
  }
  if (ec != std::errc() || end != text.data() + text.size())
    throw ValueError(std::string("expects a number") + (or_null ? " or null / none" : "") + ", got " + describe(value));
  // The shared rule (numbers.h): finite and not subnormal; the key's range is checked later.
  if (const std::string problem = number_problem(result, NumberRule::kFinite); !problem.empty())
    throw ValueError(problem.substr(0, problem.find(", got ")) + ", got " + value.text);
  return result;
}

}  // namespace

double parse_number(const ScalarValue& value) {
  require_plain(value, "a number");
  return parse_finite(value, false);
}

std::optional<double> parse_optional_number(const ScalarValue& value) {
  if (value.form == ScalarValue::Form::kNull) return std::nullopt;
  if (value.form == ScalarValue::Form::kPlain && is_none(value.text)) return std::nullopt;
  if (value.form == ScalarValue::Form::kQuoted)
    throw ValueError("expects a number or null / none, got " + describe(value) + " (remove the quotes)");
  return parse_finite(value, true);
}

std::string parse_text(const ScalarValue& value) {
  return value.form == ScalarValue::Form::kNull ? std::string() : value.text;
}

std::string parse_choice(const ScalarValue& value, const std::vector<std::string>& choices) {
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  if (value.form != ScalarValue::Form::kNull &&
      std::find(choices.begin(), choices.end(), value.text) != choices.end())
    return value.text;
  throw ValueError("must be one of " + list + ", got " + describe(value));
}

std::string format_double(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  return core::format_shortest(value);
}

std::string double_quoted(std::string_view text) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out = "\"";
  for (char ch : text) {
    auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          out += "\\x";
          out += kHex[c >> 4];
          out += kHex[c & 0xf];
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

bool is_plain_word(std::string_view text) {
  if (text.empty() || !std::isalpha(static_cast<unsigned char>(text[0]))) return false;
  for (char c : text)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  static const char* const kReserved[] = {"null", "true", "false", "yes", "no", "on", "off", "y", "n", "none"};
  std::string t = lower(text);
  return std::none_of(std::begin(kReserved), std::end(kReserved), [&](const char* r) { return t == r; });
}

}  // namespace anacal::config::detail
