// core::format_shortest / format_significant: the one definition of the number forms that ~20
// local helpers wrote before (std::to_chars, "%.Ng" and ostream precision(N)); their texts must
// stay byte-identical, so the forms are pinned against what the former helpers produced.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "anacal/core/number_text.h"

namespace anacal::core {
namespace {

const double kValues[] = {0.0, -0.0, 1.0, 0.1, 0.59574, 1.0 / 3.0, -2.5e-7, 1e16, 123456789.123456789, 6.02214076e23,
                          std::numeric_limits<double>::min(), std::numeric_limits<double>::max(),
                          std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()};

TEST(NumberText, SignificantIsPrintfGAndOstreamPrecision) {
  for (const double v : kValues)
    for (const int digits : {6, 8, 10, 17}) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.*g", digits, v);
      std::ostringstream s;
      s.precision(digits);
      s << v;
      EXPECT_EQ(format_significant(v, digits), buf) << v << " " << digits;
      EXPECT_EQ(format_significant(v, digits), s.str()) << v << " " << digits;
    }
  EXPECT_EQ(format_significant(0.59574, 6), "0.59574");
  EXPECT_EQ(format_significant(0.1, 17), "0.10000000000000001");
}

TEST(NumberText, ShortestIsToCharsAndReadsBack) {
  for (const double v : kValues) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    EXPECT_EQ(format_shortest(v), std::string(buf, r.ptr)) << v;
    if (std::isfinite(v)) EXPECT_EQ(std::strtod(format_shortest(v).c_str(), nullptr), v) << v;
  }
  EXPECT_EQ(format_shortest(0.1), "0.1");
  EXPECT_EQ(format_shortest(1e16), "1e+16");
  EXPECT_EQ(format_shortest(-std::numeric_limits<double>::infinity()), "-inf");
}

}  // namespace
}  // namespace anacal::core
