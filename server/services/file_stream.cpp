#include "file_stream.h"

#include <fstream>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "anacal/wire_limits.h"

namespace anacal::server {
namespace {

// The one chunking routine. `next(max)` returns the next piece of at most `max` bytes (empty at
// the end) and `at_end()` says whether anything follows it, so the last chunk, possibly empty for
// empty data, carries the digest.
template <typename Source>
bool stream_chunks(Source& source, const std::string& name, const std::string& file_name, std::size_t chunk_bytes,
                   const ChunkEmit& emit, std::stop_token stop) {
  if (chunk_bytes == 0) chunk_bytes = wire::kChunkBytes;
  core::Sha256 sha;
  std::int64_t offset = 0;
  while (true) {
    const std::string_view piece = source.next(chunk_bytes);
    if (stop.stop_requested()) return false;
    v1::FileChunk chunk;
    chunk.set_name(name);
    chunk.set_file_name(file_name);
    chunk.set_offset(offset);
    chunk.set_data(piece.data(), piece.size());
    sha.update(piece.data(), piece.size());
    offset += static_cast<std::int64_t>(piece.size());
    if (piece.size() < chunk_bytes || source.at_end()) {
      chunk.set_last(true);
      chunk.set_total_bytes(offset);
      chunk.set_sha256(sha.hex_digest());
      return emit(chunk);
    }
    if (!emit(chunk)) return false;
  }
}

class FileSource {
 public:
  explicit FileSource(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) core::fail(core::ErrorCode::kNotFound, path + ": cannot open the output to stream it");
  }
  std::string_view next(std::size_t max) {
    buf_.resize(max);
    in_.read(buf_.data(), static_cast<std::streamsize>(max));
    const auto got = static_cast<std::size_t>(in_.gcount());
    if (in_.bad()) core::fail(core::ErrorCode::kDataLoss, path_ + ": read error while streaming");
    return {buf_.data(), got};
  }
  bool at_end() {
    const bool end = in_.peek() == std::char_traits<char>::eof();
    if (in_.bad()) core::fail(core::ErrorCode::kDataLoss, path_ + ": read error while streaming");
    return end;
  }

 private:
  const std::string& path_;
  std::ifstream in_;
  std::vector<char> buf_;
};

class MemorySource {
 public:
  explicit MemorySource(std::string_view bytes) : rest_(bytes) {}
  std::string_view next(std::size_t max) {
    const std::string_view piece = rest_.substr(0, max);
    rest_.remove_prefix(piece.size());
    return piece;
  }
  bool at_end() const { return rest_.empty(); }

 private:
  std::string_view rest_;
};

}  // namespace

bool stream_file(const std::string& path, const std::string& name, const std::string& file_name, std::size_t chunk_bytes,
                 const ChunkEmit& emit, std::stop_token stop) {
  FileSource source(path);
  return stream_chunks(source, name, file_name, chunk_bytes, emit, std::move(stop));
}

bool stream_bytes(std::string_view bytes, const std::string& name, const std::string& file_name, std::size_t chunk_bytes,
                  const ChunkEmit& emit, std::stop_token stop) {
  MemorySource source(bytes);
  return stream_chunks(source, name, file_name, chunk_bytes, emit, std::move(stop));
}

}  // namespace anacal::server
