#pragma once
// Rules every proto -> core conversion shares: an unset (zero) proto scalar means the core's
// default, and a malformed field is kInvalidArgument naming it.
#include <string>

#include "anacal/core/error.h"

namespace anacal::proto_convert {

template <class T>
T or_default(T value, T fallback) {
  return value == T{} ? fallback : value;
}

[[noreturn]] inline void bad_field(const std::string& message) {
  core::fail(core::ErrorCode::kInvalidArgument, message);
}

}  // namespace anacal::proto_convert
