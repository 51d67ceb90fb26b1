#pragma once
// SHA-256 (FIPS 180-4) for configuration digests and file checksums in provenance headers, through
// OpenSSL's libcrypto (EVP interface): it picks the fastest code for the CPU (SHA extensions,
// AVX2, ...) at run time.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace anacal::core {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256& other);  // copies the state so far
  Sha256& operator=(const Sha256& other);
  Sha256(Sha256&& other) noexcept;
  Sha256& operator=(Sha256&& other) noexcept;

  void update(const void* data, std::size_t size);
  void update(std::string_view text) { update(text.data(), text.size()); }
  std::array<std::uint8_t, 32> digest();  // finalises; the object must not be updated afterwards
  std::string hex_digest();

 private:
  void* context_ = nullptr;  // EVP_MD_CTX (no OpenSSL header here)
};

std::string sha256_hex(std::string_view text);
// Streams the file (a regular file only, at most its size at open: input_file.h); throws
// core::Error (kNotFound / kPermissionDenied / kInvalidArgument / kDataLoss) naming it.
std::string sha256_file_hex(const std::string& path);

}  // namespace anacal::core
