#pragma once
// The ErrorCode a call throws (core::Error), or kOk when it throws nothing: for tests that check
// which error a refusal carries.
#include <functional>

#include "anacal/core/error.h"

namespace anacal::testing {

inline core::ErrorCode code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::Error& e) {
    return e.code();
  }
  return core::ErrorCode::kOk;
}

}  // namespace anacal::testing
