#pragma once
// Streams a file as anacal.v1 FileChunk messages: chunks of at most `chunk_bytes`, offsets in
// order, the last one with `last`, `total_bytes` and the SHA-256 of the whole file. `emit`
// returns false when the client is gone (Writer::Write failed); streaming then stops.
#include <cstddef>
#include <functional>
#include <stop_token>
#include <string>

#include "anacal/v1/common.pb.h"

namespace anacal::server {

// Returns false if `emit` refused a chunk or `stop` tripped. kNotFound / kDataLoss naming the file.
bool stream_file(const std::string& path, const std::string& name, const std::string& file_name, std::size_t chunk_bytes,
                 const std::function<bool(const v1::FileChunk&)>& emit, std::stop_token stop = {});

}  // namespace anacal::server
