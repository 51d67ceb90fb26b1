#include "anacal/core/sha256.h"

#include <openssl/evp.h>

#include <utility>

#include "anacal/core/error.h"
#include "anacal/core/input_file.h"

namespace anacal::core {
namespace {

EVP_MD_CTX* ctx(void* p) { return static_cast<EVP_MD_CTX*>(p); }

// libcrypto fails only when it cannot allocate (or the digest is missing from a broken install).
[[noreturn]] void crypto_failure(const char* what) {
  fail(ErrorCode::kInternal, std::string("SHA-256: OpenSSL ") + what + " failed");
}

EVP_MD_CTX* new_context() {
  EVP_MD_CTX* c = EVP_MD_CTX_new();
  if (!c) crypto_failure("EVP_MD_CTX_new");
  if (EVP_DigestInit_ex(c, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(c);
    crypto_failure("EVP_DigestInit_ex");
  }
  return c;
}

}  // namespace

Sha256::Sha256() : context_(new_context()) {}

Sha256::~Sha256() { EVP_MD_CTX_free(ctx(context_)); }

Sha256::Sha256(const Sha256& other) : context_(EVP_MD_CTX_new()) {
  if (!context_) crypto_failure("EVP_MD_CTX_new");
  if (EVP_MD_CTX_copy_ex(ctx(context_), ctx(other.context_)) != 1) {
    EVP_MD_CTX_free(ctx(context_));
    crypto_failure("EVP_MD_CTX_copy_ex");
  }
}

Sha256& Sha256::operator=(const Sha256& other) {
  if (this != &other) {
    Sha256 copy(other);
    std::swap(context_, copy.context_);
  }
  return *this;
}

Sha256::Sha256(Sha256&& other) noexcept : context_(std::exchange(other.context_, nullptr)) {}

Sha256& Sha256::operator=(Sha256&& other) noexcept {
  std::swap(context_, other.context_);
  return *this;
}

void Sha256::update(const void* data, std::size_t size) {
  if (size == 0) return;
  if (!context_) fail(ErrorCode::kInternal, "SHA-256: update of a moved-from digest");
  if (EVP_DigestUpdate(ctx(context_), data, size) != 1) crypto_failure("EVP_DigestUpdate");
}

std::array<std::uint8_t, 32> Sha256::digest() {
  if (!context_) fail(ErrorCode::kInternal, "SHA-256: digest of a moved-from digest");
  std::array<std::uint8_t, 32> out{};
  unsigned int length = 0;
  if (EVP_DigestFinal_ex(ctx(context_), out.data(), &length) != 1 || length != out.size())
    crypto_failure("EVP_DigestFinal_ex");
  return out;
}

std::string Sha256::hex_digest() {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s;
  for (std::uint8_t byte : digest()) {
    s.push_back(kHex[byte >> 4]);
    s.push_back(kHex[byte & 15]);
  }
  return s;
}

std::string sha256_hex(std::string_view text) {
  Sha256 h;
  h.update(text);
  return h.hex_digest();
}

std::string sha256_file_hex(const std::string& path) {
  InputFile file(path);  // regular files only, read up to their size at open
  return sha256_hex(file);
}

}  // namespace anacal::core
