#pragma once
// One UploadImage stream into a spool file. The receiving thread only checks messages and reads
// from the network; a second thread hashes and writes each chunk, so the file's SHA-256 costs no
// transfer time. The checksum comes from the header or from a trailer (clients that hash while
// sending); a missing, malformed or contradictory checksum is refused.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "anacal/v1/measure.pb.h"

namespace anacal::server {

struct UploadRules {
  std::int64_t max_upload_bytes = 0;
  std::int64_t chunk_bytes = 0;
};

struct ReceivedUpload {
  std::string file_name;  // the client's base name ("upload.fits" when it gave none)
  std::int64_t bytes = 0;
  std::string sha256;     // verified, lower-case hex
};

// Reads the whole stream into `part`. `read` returns false at the end of the stream; `reserve`
// is called with total_bytes once the header passed (it may throw kResourceExhausted);
// `cancelled` is polled per message. Throws core::Error: kInvalidArgument for a malformed stream
// or a non-FITS file, kDataLoss for a size or checksum mismatch, kResourceExhausted for limits.
ReceivedUpload receive_upload(const std::function<bool(v1::UploadImageRequest&)>& read,
                              const std::function<bool()>& cancelled,
                              const std::function<void(std::int64_t)>& reserve, const UploadRules& rules,
                              const std::filesystem::path& part);

}  // namespace anacal::server
