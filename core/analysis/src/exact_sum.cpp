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

std::string ExactSum::to_hex() const {
  __extension__ typedef unsigned __int128 U;
  U u = static_cast<U>(v_);
  std::string out(32, '0');
  for (int i = 31; i >= 0; --i, u >>= 4) out[i] = "0123456789abcdef"[static_cast<int>(u & 0xf)];
  return out;
}

ExactSum ExactSum::from_hex(std::string_view text) {
  __extension__ typedef unsigned __int128 U;
  if (text.size() != 32) core::fail(core::ErrorCode::kInvalidArgument, "profile sums: '" + std::string(text) + "' is not 32 hex digits");
  U u = 0;
  for (char c : text) {
    int d;
    if (c >= '0' && c <= '9') d = c - '0';
    else if (c >= 'a' && c <= 'f') d = c - 'a' + 10;
    else core::fail(core::ErrorCode::kInvalidArgument, "profile sums: '" + std::string(text) + "' is not 32 hex digits");
    u = (u << 4) | static_cast<U>(d);
  }
  ExactSum s;
  s.v_ = static_cast<Fixed>(u);
  return s;
}

}  // namespace anacal::analysis
