#pragma once
// Helpers shared by the core/config tests.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"

namespace anacal::config::testing {

inline Settings build_from(std::string_view yaml, const std::vector<std::string>& sets = {},
                           std::string_view origin = "test.yaml") {
  ConfigBuilder builder;
  if (!yaml.empty()) builder.add_yaml_text(yaml, origin);
  for (const auto& s : sets) builder.add_override(s);
  return builder.build();
}

// Runs `action`, expecting a core::Error with `code`; returns its message ("" if none was thrown).
inline std::string error_message(const std::function<void()>& action, core::ErrorCode code) {
  try {
    action();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected core::Error, got std::exception: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "expected an error";
  return "";
}

inline std::string invalid_yaml(std::string_view yaml, const std::vector<std::string>& sets = {}) {
  return error_message([&] { build_from(yaml, sets, "bad.yaml"); }, core::ErrorCode::kInvalidArgument);
}

inline std::string invalid_set(const std::string& assignment) { return invalid_yaml("", {assignment}); }

}  // namespace anacal::config::testing
