// One rule for user-given numbers (issue 12): 0 where a positive value is needed, negative, NaN,
// Inf and subnormal values (1e-320 was accepted as a noise variance) are refused the same way in
// settings (YAML, --set) and by the helper the CLI options use, with a message naming the key.
#include <limits>

#include "anacal/config/numbers.h"
#include "config_test_util.h"

namespace anacal::config {
namespace {

using ::testing::HasSubstr;
using testing::error_message;
using testing::invalid_yaml;

TEST(NumberRule, RefusesZeroNegativeNonFiniteAndSubnormalWhereAPositiveValueIsNeeded) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (double bad : {0.0, -0.0, -1.0, nan, inf, -inf, 1e-320, std::numeric_limits<double>::denorm_min()})
    EXPECT_NE(number_problem(bad, NumberRule::kPositive), "") << bad;
  for (double good : {1e-300, 0.2, 1e300}) EXPECT_EQ(number_problem(good, NumberRule::kPositive), "") << good;
  EXPECT_EQ(number_problem(0.0, NumberRule::kNonNegative), "");
  EXPECT_NE(number_problem(-1e-3, NumberRule::kNonNegative), "");
  EXPECT_EQ(number_problem(-5.0, NumberRule::kFinite), "");
  EXPECT_NE(number_problem(-1e-320, NumberRule::kFinite), "");
  EXPECT_THAT(number_problem(1e-320, NumberRule::kPositive), HasSubstr("subnormal"));
}

TEST(NumberRule, RequireNumberNamesTheOption) {
  const std::string m = error_message([] { require_number("--noise-variance", 0.0, NumberRule::kPositive); },
                                      core::ErrorCode::kInvalidArgument);
  EXPECT_THAT(m, HasSubstr("--noise-variance"));
  EXPECT_THAT(m, HasSubstr("> 0"));
}

// Range-checked CLI options (simulate --size, --g, --threads, ...) went through CLI11's checks,
// which accept NaN (neither < lo nor > hi) and exit 2; they now share this rule (exit 3).
TEST(NumberRule, RangeRefusesValuesOutsideTheBoundsAndNonFiniteOrSubnormalOnes) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (double bad : {63.0, 20001.0, nan, inf, -inf}) EXPECT_NE(number_problem(bad, 64, 20000), "") << bad;
  for (double good : {64.0, 600.0, 20000.0}) EXPECT_EQ(number_problem(good, 64, 20000), "") << good;
  EXPECT_NE(number_problem(1e-320, 0, 1), "");
  EXPECT_EQ(number_problem(0.0, 0, 0.99), "");
  EXPECT_EQ(number_problem(10, 64, 100000), "must be in [64, 100000], got 10");
  EXPECT_EQ(number_problem(1.5, 0, 0.99), "must be in [0, 0.99], got 1.5");
  const std::string m =
      error_message([] { require_number("--size", 10, 64, 20000); }, core::ErrorCode::kInvalidArgument);
  EXPECT_THAT(m, HasSubstr("--size: must be in [64, 20000], got 10"));
}

TEST(NumberRule, SettingsRefuseSubnormalValuesFromSetAndYaml) {
  EXPECT_THAT(invalid_yaml("", {"observation.noise_variance=1e-320"}), HasSubstr("observation.noise_variance"));
  EXPECT_THAT(invalid_yaml("", {"observation.noise_variance=1e-320"}), HasSubstr("subnormal"));
  EXPECT_THAT(invalid_yaml("observation:\n  pixel_scale: 4.9e-324\n"), HasSubstr("observation.pixel_scale"));
  EXPECT_THAT(invalid_yaml("", {"observation.noise_variance=0"}), HasSubstr("observation.noise_variance"));
  EXPECT_THAT(invalid_yaml("", {"observation.pixel_scale=0"}), HasSubstr("observation.pixel_scale"));
  EXPECT_THAT(invalid_yaml("", {"observation.noise_variance=nan"}), HasSubstr("finite"));
  EXPECT_NO_THROW(testing::build_from("", {"observation.noise_variance=1e-300"}));
}

}  // namespace
}  // namespace anacal::config
