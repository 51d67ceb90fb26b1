#pragma once
// SHA-256 block compression: a portable version and, on x86-64 CPUs with the SHA extensions, one
// using them (~8x faster; uploads hash every byte on both ends). Chosen once at run time.
#include <array>
#include <cstddef>
#include <cstdint>

namespace anacal::core::sha256_detail {

using State = std::array<std::uint32_t, 8>;
using BlockFunction = void (*)(State& state, const std::uint8_t* data, std::size_t blocks);

void compress_portable(State& state, const std::uint8_t* data, std::size_t blocks);
// nullptr when the CPU (or the build target) lacks the SHA extensions.
BlockFunction hardware_compress();
// The function update() uses; ANACAL_SHA256=portable forces the portable one (for tests/benchmarks).
BlockFunction selected_compress();

extern const std::array<std::uint32_t, 64> kRound;

}  // namespace anacal::core::sha256_detail
