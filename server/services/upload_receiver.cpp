#include "upload_receiver.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <optional>

#include "anacal/core/chunk_worker.h"
#include "anacal/core/error.h"
#include "anacal/core/sha256.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using core::fail;

std::string lower_hex(std::string s, const std::string& what, const std::string& name) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (s.size() != 64 || !std::all_of(s.begin(), s.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); }))
    fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": " + what + " must be 64 hex digits");
  return s;
}

bool is_fits_start(const std::string& first) { return first.rfind("SIMPLE  =", 0) == 0; }

}  // namespace

// ---- receive_upload -----------------------------------------------------------------------------

ReceivedUpload receive_upload(const std::function<bool(v1::UploadImageRequest&)>& read,
                              const std::function<bool()>& cancelled,
                              const std::function<void(std::int64_t)>& reserve, const UploadRules& rules,
                              const std::filesystem::path& part) {
  v1::UploadImageRequest msg;
  if (!read(msg)) fail(ErrorCode::kInvalidArgument, "UploadImage: empty stream (the first message must be the header)");
  if (msg.part_case() != v1::UploadImageRequest::kHeader)
    fail(ErrorCode::kInvalidArgument, "UploadImage: the first message must be the header");
  const v1::UploadHeader header = msg.header();
  ReceivedUpload got;
  got.file_name = header.file_name().empty() ? "upload.fits" : std::filesystem::path(header.file_name()).filename().string();
  const std::string& name = got.file_name;
  const std::int64_t total = header.total_bytes();
  if (total <= 0) fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": header.total_bytes must be > 0");
  if (total > rules.max_upload_bytes)
    fail(ErrorCode::kResourceExhausted, "UploadImage " + name + ": " + std::to_string(total) +
                                            " bytes exceed max_upload_bytes " + std::to_string(rules.max_upload_bytes));
  std::string header_sha;
  if (!header.sha256().empty()) header_sha = lower_hex(header.sha256(), "header.sha256", name);
  if (!header.content_type().empty() && header.content_type() != "application/fits")
    fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": content_type '" + header.content_type() +
                                          "' (only application/fits)");
  reserve(total);

  std::ofstream out(part, std::ios::binary | std::ios::trunc);
  if (!out) fail(ErrorCode::kInternal, "UploadImage: cannot create " + part.string() + " in the spool");
  core::Sha256 sha;
  core::ChunkWorker writer([&](const std::string& chunk) {
    sha.update(chunk.data(), chunk.size());
    out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    if (!out) fail(ErrorCode::kResourceExhausted, "UploadImage " + name + ": writing the spool file failed (disk full?)");
  });
  std::int64_t received = 0;
  std::string first_block;
  std::optional<std::string> trailer_sha;
  while (read(msg)) {
    if (cancelled()) fail(ErrorCode::kCancelled, "UploadImage " + name + ": cancelled by the client");
    if (trailer_sha) fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": a message after the trailer");
    if (msg.part_case() == v1::UploadImageRequest::kTrailer) {
      trailer_sha = lower_hex(msg.trailer().sha256(), "trailer.sha256", name);
      continue;
    }
    if (msg.part_case() != v1::UploadImageRequest::kChunk)
      fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": a second header after the first");
    std::string& chunk = *msg.mutable_chunk();
    if (static_cast<std::int64_t>(chunk.size()) > rules.chunk_bytes)
      fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": a chunk of " + std::to_string(chunk.size()) +
                                            " bytes exceeds chunk_bytes " + std::to_string(rules.chunk_bytes));
    received += static_cast<std::int64_t>(chunk.size());
    if (received > total)
      fail(ErrorCode::kDataLoss, "UploadImage " + name + ": more bytes than header.total_bytes " + std::to_string(total));
    if (first_block.size() < 80) first_block += chunk.substr(0, 80 - first_block.size());
    if (first_block.size() >= 30 && !is_fits_start(first_block))
      fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": not a FITS file (it does not start with SIMPLE  =)");
    writer.push(std::move(chunk));
    *msg.mutable_chunk() = writer.recycled();  // lets the next parse reuse a buffer
  }
  if (cancelled()) fail(ErrorCode::kCancelled, "UploadImage " + name + ": cancelled by the client");
  writer.finish();
  out.close();
  if (!out) fail(ErrorCode::kResourceExhausted, "UploadImage " + name + ": closing the spool file failed (disk full?)");
  const std::string digest = sha.hex_digest();
  if (received != total)
    fail(ErrorCode::kDataLoss, "UploadImage " + name + ": received " + std::to_string(received) + " of " +
                                   std::to_string(total) + " bytes (truncated upload)");
  if (first_block.size() < 30 || !is_fits_start(first_block))
    fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": not a FITS file (it does not start with SIMPLE  =)");
  if (header_sha.empty() && !trailer_sha)
    fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": no SHA-256 (give header.sha256 or end with an UploadTrailer)");
  if (!header_sha.empty() && trailer_sha && header_sha != *trailer_sha)
    fail(ErrorCode::kInvalidArgument, "UploadImage " + name + ": header.sha256 " + header_sha +
                                          " and trailer.sha256 " + *trailer_sha + " disagree");
  const std::string& expected = trailer_sha ? *trailer_sha : header_sha;
  if (digest != expected)
    fail(ErrorCode::kDataLoss, "UploadImage " + name + ": SHA-256 mismatch (received " + digest + ", the client says " +
                                   expected + ")");
  if (total % 2880 != 0)
    fail(ErrorCode::kDataLoss, "UploadImage " + name + ": " + std::to_string(total) +
                                   " bytes is not a whole number of 2880-byte FITS blocks (truncated file)");
  got.bytes = total;
  got.sha256 = digest;
  return got;
}

}  // namespace anacal::server
