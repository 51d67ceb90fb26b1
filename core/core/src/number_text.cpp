#include "anacal/core/number_text.h"

#include <charconv>
#include <cstdio>

namespace anacal::core {

std::string format_shortest(double v) {
  char buf[64];  // always holds the shortest round-trip form of a double
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string format_significant(double v, int digits) {
  char buf[64];  // %.17g of any double is at most 24 characters
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace anacal::core
