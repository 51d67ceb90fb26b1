#include "upload_spool.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <vector>

#include "anacal/core/error.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using core::fail;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

constexpr const char* kLockName = ".anacald-spool.lock";
// A TTL beyond this is "forever" (and keeps the time arithmetic in range).
constexpr double kLongestTtlSeconds = 10.0 * 365 * 86400;

bool is_id(std::string_view s) {
  return s.size() == 32 && std::all_of(s.begin(), s.end(), [](char c) {
           return std::isdigit(static_cast<unsigned char>(c)) || (c >= 'a' && c <= 'f');
         });
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

std::string bytes_text(std::int64_t b) { return std::to_string(b); }

}  // namespace

void UploadSpool::Ledger::give_back(const std::string& client, std::int64_t bytes) {
  std::lock_guard lock(mutex);
  total -= bytes;
  const auto it = by_client.find(client);
  if (it != by_client.end() && (it->second -= bytes) <= 0) by_client.erase(it);
}

UploadSpool::Entry::~Entry() {
  std::error_code ec;
  fs::remove(path, ec);
  if (ledger) ledger->give_back(client, bytes);
}

UploadSpool::UploadSpool(fs::path dir, std::int64_t max_bytes, double ttl_s, std::int64_t max_bytes_per_client)
    : dir_(std::move(dir)),
      max_bytes_(max_bytes),
      max_bytes_per_client_(max_bytes_per_client > 0 ? std::min(max_bytes_per_client, max_bytes) : max_bytes),
      ttl_s_(ttl_s) {
  if (!dir_.empty()) {  // an env built by hand without a spool (tests of other services) has none
    const fs::path lock_path = dir_ / kLockName;
    lock_fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (lock_fd_ < 0)
      fail(ErrorCode::kPermissionDenied, "spool_dir " + dir_.string() + ": cannot create " + kLockName + " (" +
                                             std::strerror(errno) + ")");
    if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(lock_fd_);
      lock_fd_ = -1;
      if (err == EWOULDBLOCK)
        fail(ErrorCode::kFailedPrecondition, "spool_dir " + dir_.string() +
                                                 ": in use by another anacald (it holds " + kLockName +
                                                 "); give each daemon its own spool_dir");
      fail(ErrorCode::kPermissionDenied, "spool_dir " + dir_.string() + ": cannot lock " + kLockName + " (" +
                                             std::strerror(err) + ")");
    }
  }
  expiry_ = std::jthread([this](std::stop_token stop) { expiry_loop(stop); });
}

UploadSpool::~UploadSpool() {
  expiry_.request_stop();
  if (expiry_.joinable()) expiry_.join();
  {
    std::lock_guard lock(mutex_);
    entries_.clear();  // files of entries nobody uses any more go now
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
}

void UploadSpool::reserve(const std::string& client, std::int64_t bytes) {
  expire();
  std::lock_guard lock(ledger_->mutex);
  const std::int64_t held = ledger_->total;
  if (held + bytes > max_bytes_)
    fail(ErrorCode::kResourceExhausted, "the upload spool is full: " + bytes_text(held) + " bytes held + " +
                                            bytes_text(bytes) + " requested > max_spool_bytes " +
                                            bytes_text(max_bytes_) + "; delete uploads or retry later");
  const auto it = ledger_->by_client.find(client);
  const std::int64_t mine = it == ledger_->by_client.end() ? 0 : it->second;
  if (mine + bytes > max_bytes_per_client_)
    fail(ErrorCode::kResourceExhausted, "client " + client + ": " + bytes_text(mine) + " bytes held in the spool + " +
                                            bytes_text(bytes) + " requested > max_spool_bytes_per_client " +
                                            bytes_text(max_bytes_per_client_) +
                                            "; measure or delete your uploads (DeleteUpload) first");
  ledger_->total += bytes;
  ledger_->by_client[client] += bytes;
}

void UploadSpool::unreserve(const std::string& client, std::int64_t bytes) { ledger_->give_back(client, bytes); }

std::shared_ptr<UploadSpool::Entry> UploadSpool::add(std::string client, std::string id, std::string file_name,
                                                     fs::path path, std::int64_t bytes, std::string sha256) {
  auto e = std::make_shared<Entry>();
  e->id = id;
  e->file_name = std::move(file_name);
  e->client = std::move(client);
  e->path = std::move(path);
  e->bytes = bytes;
  e->sha256 = std::move(sha256);
  e->expires = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(std::min(ttl_s_, kLongestTtlSeconds)));
  e->ledger = ledger_;
  {
    std::lock_guard lock(mutex_);
    entries_[id] = e;
    ++additions_;
  }
  entries_changed_.notify_all();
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
  std::shared_ptr<Entry> dropped;  // released outside the lock
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(id);
  if (it == entries_.end()) return false;
  dropped = std::move(it->second);
  entries_.erase(it);
  return true;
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

void UploadSpool::expiry_loop(std::stop_token stop) {
  std::unique_lock lock(mutex_);
  while (!stop.stop_requested()) {
    auto next = Clock::time_point::max();
    for (const auto& [id, e] : entries_) next = std::min(next, e->expires);
    const std::uint64_t seen = additions_;
    const auto added = [&] { return additions_ != seen; };  // the earliest expiry may have changed
    if (next == Clock::time_point::max()) entries_changed_.wait(lock, stop, added);
    else entries_changed_.wait_until(lock, stop, next, added);
    if (stop.stop_requested() || Clock::now() < next) continue;
    lock.unlock();
    expire();  // files are removed outside the lock
    lock.lock();
  }
}

std::int64_t UploadSpool::bytes_held() const {
  std::lock_guard lock(ledger_->mutex);
  return ledger_->total;
}

std::int64_t UploadSpool::bytes_held(const std::string& client) const {
  std::lock_guard lock(ledger_->mutex);
  const auto it = ledger_->by_client.find(client);
  return it == ledger_->by_client.end() ? 0 : it->second;
}

std::size_t UploadSpool::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

bool UploadSpool::is_spool_file_name(const std::string& name) {
  const std::string_view n(name);
  if (ends_with(n, ".fits") && is_id(n.substr(0, n.size() - 5))) return true;  // <id>.fits
  if (n.empty() || n.front() != '.') return false;
  for (std::string_view suffix : {".part", ".fits", ".ecsv"})
    if (ends_with(n, suffix) && is_id(n.substr(1, n.size() - 1 - suffix.size()))) return true;
  return false;
}

bool UploadSpool::is_simulation_dir_name(const std::string& name) {
  // SimulationService's temporary output directories: "simulate-<digits>-<digits>".
  static const std::string prefix = "simulate-";
  if (name.rfind(prefix, 0) != 0) return false;
  const std::string rest = name.substr(prefix.size());
  const auto dash = rest.find('-');
  const auto digits = [](std::string_view s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  };
  return dash != std::string::npos && digits(std::string_view(rest).substr(0, dash)) &&
         digits(std::string_view(rest).substr(dash + 1));
}

UploadSpool::Leftovers UploadSpool::remove_leftovers() {
  Leftovers removed;
  if (dir_.empty()) return removed;
  std::vector<fs::path> found, simulations;  // listed first: no removal while the directory is being read
  std::error_code ec;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code file_ec;
    const std::string name = it->path().filename().string();
    if (is_spool_file_name(name) && it->is_regular_file(file_ec)) found.push_back(it->path());
    else if (is_simulation_dir_name(name) && it->is_directory(file_ec) && !it->is_symlink(file_ec))
      simulations.push_back(it->path());
  }
  for (const auto& d : simulations) {
    std::int64_t bytes = 0;
    std::error_code walk_ec;
    for (fs::recursive_directory_iterator it(d, walk_ec), end; !walk_ec && it != end; it.increment(walk_ec)) {
      std::error_code file_ec;
      if (it->is_regular_file(file_ec)) bytes += static_cast<std::int64_t>(it->file_size(file_ec));
    }
    std::error_code rm_ec;
    const auto n = fs::remove_all(d, rm_ec);
    if (n != static_cast<std::uintmax_t>(-1) && n > 0) {
      removed.files += static_cast<std::size_t>(n) - 1;  // the directory itself aside
      removed.bytes += bytes;
    }
  }
  std::lock_guard lock(mutex_);
  for (const auto& path : found) {
    bool known = false;
    for (const auto& [id, e] : entries_) known = known || e->path == path;
    if (known) continue;
    std::error_code file_ec;
    const auto size = fs::file_size(path, file_ec);
    const std::int64_t bytes = file_ec ? 0 : static_cast<std::int64_t>(size);
    if (fs::remove(path, file_ec)) {
      ++removed.files;
      removed.bytes += bytes;
    }
  }
  return removed;
}

PendingUpload::PendingUpload(UploadSpool& spool, std::string client, std::string id)
    : spool_(spool), client_(std::move(client)), id_(std::move(id)), path_(spool.dir() / ("." + id_ + ".part")) {}

PendingUpload::~PendingUpload() {
  if (committed_) return;
  std::error_code ec;
  fs::remove(path_, ec);
  if (reserved_) spool_.unreserve(client_, reserved_);
}

void PendingUpload::reserve(std::int64_t bytes) {
  spool_.reserve(client_, bytes);
  reserved_ += bytes;
}

std::shared_ptr<UploadSpool::Entry> PendingUpload::commit(std::string file_name, std::int64_t bytes, std::string sha256) {
  const fs::path final_path = spool_.dir() / (id_ + ".fits");
  fs::rename(path_, final_path);
  path_ = final_path;  // until add() returns, this file is still ours to remove
  auto entry = spool_.add(client_, id_, std::move(file_name), final_path, bytes, std::move(sha256));
  committed_ = true;
  return entry;
}

}  // namespace anacal::server
