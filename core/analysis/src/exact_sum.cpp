#include "anacal/analysis/exact_sum.h"

#include <cmath>
#include <string>

#include "anacal/core/error.h"

namespace anacal::analysis {

void ExactSum::add(double x) {
  if (!std::isfinite(x) || std::abs(x) >= 0x1.0p62)
    core::fail(core::ErrorCode::kInvalidArgument,
               "profile sums: term " + std::to_string(x) + " is not finite or exceeds 2^62 in magnitude");
  // ldexp is exact; nearbyint rounds to the 2^-64 grid; the result (< 2^126) converts exactly.
  v_ += static_cast<Fixed>(std::nearbyint(std::ldexp(x, 64)));
}

double ExactSum::value() const {
  // Split so that each half converts exactly; the sum rounds once.
  const Fixed hi = v_ >> 64;  // floor division by 2^64 (arithmetic shift)
  const auto lo = static_cast<std::uint64_t>(v_ - (hi << 64));
  return static_cast<double>(static_cast<std::int64_t>(hi)) + std::ldexp(static_cast<double>(lo), -64);
}

}  // namespace anacal::analysis
