#pragma once
// SHA-256 (FIPS 180-4) for configuration digests and file checksums in provenance headers.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace anacal::core {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t size);
  void update(std::string_view text) { update(text.data(), text.size()); }
  std::array<std::uint8_t, 32> digest();  // finalises; the object must not be updated afterwards
  std::string hex_digest();

 private:
  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t length_bytes_ = 0;
};

std::string sha256_hex(std::string_view text);
// Streams the file (a regular file only, at most its size at open: input_file.h); throws
// core::Error (kNotFound / kPermissionDenied / kInvalidArgument / kDataLoss) naming it.
std::string sha256_file_hex(const std::string& path);

}  // namespace anacal::core
