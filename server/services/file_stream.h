#pragma once
// Streams a file, or bytes built in memory, as anacal.v1 FileChunk messages: chunks of at most
// `chunk_bytes`, offsets in order, the last one with `last`, `total_bytes` and the SHA-256 of the
// whole file (empty data = one empty last chunk). `emit` returns false when the client is gone
// (Writer::Write failed); streaming then stops. Both go through one chunking routine.
#include <cstddef>
#include <functional>
#include <stop_token>
#include <string>
#include <string_view>

#include "anacal/v1/common.pb.h"

namespace anacal::server {

using ChunkEmit = std::function<bool(const v1::FileChunk&)>;

// Returns false if `emit` refused a chunk or `stop` tripped. kNotFound / kDataLoss naming the file.
bool stream_file(const std::string& path, const std::string& name, const std::string& file_name, std::size_t chunk_bytes,
                 const ChunkEmit& emit, std::stop_token stop = {});

// The same chunks for a file's bytes held in memory (a catalogue built by io::fits_table_bytes).
bool stream_bytes(std::string_view bytes, const std::string& name, const std::string& file_name, std::size_t chunk_bytes,
                  const ChunkEmit& emit, std::stop_token stop = {});

}  // namespace anacal::server
