#pragma once
// Argument checks shared by the cosmology parts (background, growth, power spectrum, σ table):
// kInvalidArgument naming the quantity, with the value at full precision.
#include <cmath>
#include <sstream>
#include <string>

#include "anacal/core/error.h"

namespace anacal::halo::detail {

[[noreturn]] inline void invalid(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg.precision(17);
  msg << what << " " << rule << " (got " << value << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

inline void check_redshift(double z, const char* what) {
  if (!std::isfinite(z) || z < 0) invalid(what, z, "must be a finite redshift >= 0");
}

inline void check_positive(double v, const char* what) {
  if (!std::isfinite(v) || v <= 0) invalid(what, v, "must be finite and > 0");
}

}  // namespace anacal::halo::detail
