#pragma once
// The anacal.v1 transport defaults both ends use unless configured otherwise (docs/design/service.md §4):
// anacald's chunk_bytes and max_message_bytes, and what anacal-cli sends and accepts.
namespace anacal::wire {

inline constexpr int kChunkBytes = 1 << 20;        // upload chunks and streamed output batches: 1 MiB
inline constexpr int kMaxMessageBytes = 8 << 20;   // gRPC receive and send message limit: 8 MiB

}  // namespace anacal::wire
