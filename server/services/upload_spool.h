#pragma once
// The upload spool of MeasurementService: finished uploads, their bytes and their expiry.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace anacal::server {

// Finished uploads in env.spool_dir: `<id>.fits`, written as `.<id>.part` and renamed when the
// size and SHA-256 check out. An entry removes its file when the last user lets go, so a
// DeleteUpload or expiry during a measurement never pulls the file from under it.
class UploadSpool {
 public:
  struct Entry {
    std::string id, file_name;
    std::filesystem::path path;
    std::int64_t bytes = 0;
    std::string sha256;
    std::chrono::steady_clock::time_point expires;
    std::shared_ptr<std::atomic<std::int64_t>> spool_bytes;  // given back on destruction
    ~Entry();
  };

  UploadSpool(std::filesystem::path dir, std::int64_t max_bytes, double ttl_s);
  // Reserves `bytes` of spool space for an upload in progress (kResourceExhausted when full).
  void reserve(std::int64_t bytes);
  void unreserve(std::int64_t bytes);
  std::shared_ptr<Entry> add(std::string id, std::string file_name, std::filesystem::path path, std::int64_t bytes,
                             std::string sha256);  // takes over a reservation of `bytes`
  std::shared_ptr<Entry> find(const std::string& id);  // kNotFound naming the id (expired ones too)
  bool remove(const std::string& id);
  std::size_t expire();  // drops expired entries; returns how many
  std::int64_t bytes_held() const { return bytes_->load(); }
  std::size_t size() const;
  const std::filesystem::path& dir() const { return dir_; }
  double ttl_s() const { return ttl_s_; }

 private:
  std::filesystem::path dir_;
  std::int64_t max_bytes_;
  double ttl_s_;
  // Shared with the entries, which give their bytes back when they go.
  std::shared_ptr<std::atomic<std::int64_t>> bytes_ = std::make_shared<std::atomic<std::int64_t>>(0);
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Entry>> entries_;
};

}  // namespace anacal::server
