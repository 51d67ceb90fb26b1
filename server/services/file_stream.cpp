#include "file_stream.h"

#include <fstream>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "anacal/wire_limits.h"

namespace anacal::server {

bool stream_file(const std::string& path, const std::string& name, const std::string& file_name, std::size_t chunk_bytes,
                 const std::function<bool(const v1::FileChunk&)>& emit, std::stop_token stop) {
  std::ifstream in(path, std::ios::binary);
  if (!in) core::fail(core::ErrorCode::kNotFound, path + ": cannot open the output to stream it");
  if (chunk_bytes == 0) chunk_bytes = wire::kChunkBytes;
  core::Sha256 sha;
  std::vector<char> buf(chunk_bytes);
  std::int64_t offset = 0;
  // Read one chunk ahead so the last chunk (possibly empty for an empty file) carries the digest.
  in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
  std::size_t got = static_cast<std::size_t>(in.gcount());
  while (true) {
    if (stop.stop_requested()) return false;
    v1::FileChunk chunk;
    chunk.set_name(name);
    chunk.set_file_name(file_name);
    chunk.set_offset(offset);
    chunk.set_data(buf.data(), got);
    sha.update(buf.data(), got);
    offset += static_cast<std::int64_t>(got);
    const bool more = got == buf.size() && in.peek() != std::char_traits<char>::eof();
    if (in.bad()) core::fail(core::ErrorCode::kDataLoss, path + ": read error while streaming");
    if (!more) {
      chunk.set_last(true);
      chunk.set_total_bytes(offset);
      chunk.set_sha256(sha.hex_digest());
      return emit(chunk);
    }
    if (!emit(chunk)) return false;
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    got = static_cast<std::size_t>(in.gcount());
  }
}

}  // namespace anacal::server
