#include "remote_files.h"

#include "anacal/core/error.h"

namespace anacal::cli {

using core::ErrorCode;

StreamedFiles::StreamedFiles(std::map<std::string, std::string> targets, bool overwrite)
    : targets_(std::move(targets)), overwrite_(overwrite) {}

void StreamedFiles::add(const v1::FileChunk& chunk) {
  const auto target = targets_.find(chunk.name());
  if (target == targets_.end()) core::fail(ErrorCode::kDataLoss, "the server sent an unexpected file '" + chunk.name() + "'");
  Sink& s = sinks_[chunk.name()];
  if (!s.output) {
    s.output = std::make_unique<io::AtomicOutput>(target->second, overwrite_);
    s.stream.open(s.output->temp_path(), std::ios::binary | std::ios::trunc);
    if (!s.stream) core::fail(ErrorCode::kPermissionDenied, target->second + ": cannot write");
  }
  if (s.complete || chunk.offset() != s.bytes)
    core::fail(ErrorCode::kDataLoss, target->second + ": chunk at offset " + std::to_string(chunk.offset()) + ", expected " +
                                         std::to_string(s.bytes));
  s.stream.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
  s.sha.update(chunk.data().data(), chunk.data().size());
  s.bytes += static_cast<std::int64_t>(chunk.data().size());
  if (!chunk.last()) return;
  s.stream.close();
  if (!s.stream) core::fail(ErrorCode::kInternal, target->second + ": write failed");
  const std::string sha = s.sha.hex_digest();
  if (chunk.total_bytes() != s.bytes || chunk.sha256() != sha)
    core::fail(ErrorCode::kDataLoss, target->second + ": received " + std::to_string(s.bytes) + " bytes with SHA-256 " + sha +
                                         ", the server announced " + std::to_string(chunk.total_bytes()) + " bytes, " +
                                         chunk.sha256());
  s.complete = true;
}

void StreamedFiles::commit_all() {
  for (const auto& [name, path] : targets_) {
    const auto it = sinks_.find(name);
    if (it == sinks_.end() || !it->second.complete)
      core::fail(ErrorCode::kDataLoss, path + ": the server did not send the whole file");
  }
  for (auto& [name, s] : sinks_) s.output->commit();
}

}  // namespace anacal::cli
