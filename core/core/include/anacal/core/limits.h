#pragma once
// Limits the core enforces by default and the server reports (docs/design/service.md §4).
#include <cstdint>

namespace anacal::core {

// The largest image (pixels) read, drawn or measured: 4 x 5000^2, the "1e8-pixel limit".
inline constexpr std::int64_t kMaxPixels = 100'000'000;

}  // namespace anacal::core
