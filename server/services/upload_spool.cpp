#include "upload_spool.h"

#include <vector>

#include "anacal/core/error.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using core::fail;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

}  // namespace

UploadSpool::Entry::~Entry() {
  std::error_code ec;
  fs::remove(path, ec);
  if (spool_bytes) spool_bytes->fetch_sub(bytes);
}

UploadSpool::UploadSpool(fs::path dir, std::int64_t max_bytes, double ttl_s)
    : dir_(std::move(dir)), max_bytes_(max_bytes), ttl_s_(ttl_s) {}

void UploadSpool::reserve(std::int64_t bytes) {
  expire();
  std::int64_t held = bytes_->load();
  do {
    if (held + bytes > max_bytes_)
      fail(ErrorCode::kResourceExhausted, "the upload spool is full: " + std::to_string(held) + " bytes held + " +
                                              std::to_string(bytes) + " requested > max_spool_bytes " +
                                              std::to_string(max_bytes_) + "; delete uploads or retry later");
  } while (!bytes_->compare_exchange_weak(held, held + bytes));
}

void UploadSpool::unreserve(std::int64_t bytes) { bytes_->fetch_sub(bytes); }

std::shared_ptr<UploadSpool::Entry> UploadSpool::add(std::string id, std::string file_name, fs::path path,
                                                     std::int64_t bytes, std::string sha256) {
  auto e = std::make_shared<Entry>();
  e->id = id;
  e->file_name = std::move(file_name);
  e->path = std::move(path);
  e->bytes = bytes;
  e->sha256 = std::move(sha256);
  e->expires = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(ttl_s_));
  e->spool_bytes = bytes_;
  std::lock_guard lock(mutex_);
  entries_[id] = e;
  return e;
}

std::shared_ptr<UploadSpool::Entry> UploadSpool::find(const std::string& id) {
  expire();
  std::lock_guard lock(mutex_);
  auto it = entries_.find(id);
  if (it == entries_.end())
    fail(ErrorCode::kNotFound, "upload_id " + id + ": no such upload (unknown, deleted or expired after " +
                                   std::to_string(static_cast<long long>(ttl_s_)) + " s)");
  return it->second;
}

bool UploadSpool::remove(const std::string& id) {
  std::lock_guard lock(mutex_);
  return entries_.erase(id) > 0;
}

std::size_t UploadSpool::expire() {
  std::vector<std::shared_ptr<Entry>> dropped;  // released outside the lock
  {
    std::lock_guard lock(mutex_);
    const auto now = Clock::now();
    for (auto it = entries_.begin(); it != entries_.end();) {
      if (it->second->expires <= now) {
        dropped.push_back(std::move(it->second));
        it = entries_.erase(it);
      } else {
        ++it;
      }
    }
  }
  return dropped.size();
}

std::size_t UploadSpool::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

}  // namespace anacal::server
