#include "job_journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
namespace fs = std::filesystem;

// Layout: magic (8 bytes), version (u32 LE), then three (u64 LE length, bytes) fields - the Job,
// the SubmitJobRequest, the fingerprint - then the SHA-256 of everything before it.
constexpr std::string_view kMagic = "ANCLJOB\n";
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kDigestSize = 32;
constexpr std::string_view kTempPrefix = ".job.pb.tmp.";  // then the writer's pid
constexpr std::uint64_t kMaxField = std::uint64_t{1} << 30;  // a record field is never near 1 GiB

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::uint64_t get_le(std::string_view in, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::uint64_t{static_cast<unsigned char>(in[at + i])} << (8 * i);
  return v;
}

std::array<std::uint8_t, 32> digest_of(std::string_view bytes) {
  core::Sha256 h;
  h.update(bytes);
  return h.digest();
}

[[noreturn]] void fail_errno(const fs::path& path, const char* what, int err) {
  const ErrorCode code = err == ENOSPC || err == EDQUOT ? ErrorCode::kResourceExhausted
                         : err == EACCES || err == EPERM || err == EROFS ? ErrorCode::kPermissionDenied
                                                                          : ErrorCode::kInternal;
  core::fail(code, path.string() + ": " + what + " failed (" + std::strerror(err) + ")");
}

void write_all(int fd, std::string_view bytes, const fs::path& path) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail_errno(path, "write", errno);
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

void fsync_directory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail_errno(dir, "open", errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) fail_errno(dir, "fsync", err);
}

}  // namespace

bool is_job_id(std::string_view name) {
  // job-<hex>-<decimal>
  if (name.size() < 7 || name.size() > 64 || name.substr(0, 4) != "job-") return false;
  const auto dash = name.find('-', 4);
  if (dash == std::string_view::npos || dash == 4 || dash + 1 == name.size()) return false;
  for (std::size_t i = 4; i < dash; ++i)
    if (!std::isxdigit(static_cast<unsigned char>(name[i]))) return false;
  for (std::size_t i = dash + 1; i < name.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
  return true;
}

std::string encode_job_entry(const JobEntry& entry) {
  std::string job, request;
  entry.job.SerializeToString(&job);
  entry.request.SerializeToString(&request);
  std::string out(kMagic);
  put_le(out, kVersion, 4);
  const std::array<const std::string*, 3> fields = {&job, &request, &entry.fingerprint};
  for (const std::string* field : fields) {
    put_le(out, field->size(), 8);
    out += *field;
  }
  const auto digest = digest_of(out);
  out.append(reinterpret_cast<const char*>(digest.data()), digest.size());
  return out;
}

std::optional<JobEntry> decode_job_entry(std::string_view bytes, std::string* why) {
  const auto bad = [&](const std::string& reason) -> std::optional<JobEntry> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (bytes.size() < kMagic.size() + 4 + kDigestSize || bytes.substr(0, kMagic.size()) != kMagic)
    return bad("not an anacald job record (no magic)");
  const std::string_view body = bytes.substr(0, bytes.size() - kDigestSize);
  const auto digest = digest_of(body);
  if (std::memcmp(digest.data(), bytes.data() + body.size(), kDigestSize) != 0)
    return bad("checksum mismatch (truncated or damaged)");
  const std::uint64_t version = get_le(body, kMagic.size(), 4);
  if (version != kVersion) return bad("record format version " + std::to_string(version) + " is not supported");
  std::size_t at = kMagic.size() + 4;
  std::array<std::string_view, 3> fields;
  for (auto& f : fields) {
    if (body.size() - at < 8) return bad("truncated record");
    const std::uint64_t n = get_le(body, at, 8);
    at += 8;
    if (n > kMaxField || n > body.size() - at) return bad("truncated record");
    f = body.substr(at, n);
    at += n;
  }
  if (at != body.size()) return bad("trailing bytes after the record");
  JobEntry e;
  if (!e.job.ParseFromArray(fields[0].data(), static_cast<int>(fields[0].size())))
    return bad("the Job message does not parse");
  if (!e.request.ParseFromArray(fields[1].data(), static_cast<int>(fields[1].size())))
    return bad("the SubmitJobRequest message does not parse");
  e.fingerprint = std::string(fields[2]);
  if (!is_job_id(e.job.job_id())) return bad("job_id '" + e.job.job_id() + "' is not a job id");
  if (e.request.work_case() == v1::SubmitJobRequest::WORK_NOT_SET) return bad("the request has no work");
  if (!v1::JobState_IsValid(e.job.state()) || e.job.state() == v1::JOB_STATE_UNSPECIFIED)
    return bad("unknown job state " + std::to_string(e.job.state()));
  return e;
}

void write_job_entry(const fs::path& results_dir, const JobEntry& entry) {
  const fs::path dir = results_dir / entry.job.job_id();
  const fs::path path = dir / kJobRecordName;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) core::fail(ErrorCode::kPermissionDenied, dir.string() + ": cannot be created (" + ec.message() + ")");
  std::string temp_name(kTempPrefix);
  temp_name += std::to_string(::getpid());
  const fs::path temp = dir / temp_name;
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail_errno(temp, "open", errno);
  try {
    write_all(fd, encode_job_entry(entry), temp);
    if (::fsync(fd) != 0) fail_errno(temp, "fsync", errno);
  } catch (...) {
    ::close(fd);
    ::unlink(temp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    fail_errno(temp, "close", err);
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    fail_errno(path, "rename", err);
  }
  fsync_directory(dir);
}

LoadedJournal load_job_journal(const fs::path& results_dir) {
  LoadedJournal out;
  std::error_code ec;
  for (fs::directory_iterator it(results_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!is_job_id(name) || !it->is_directory(ec)) continue;  // not ours: never read, never removed
    for (fs::directory_iterator f(it->path(), ec), fend; !ec && f != fend; f.increment(ec)) {
      const std::string file = f->path().filename().string();
      if (file.rfind(kTempPrefix, 0) == 0) fs::remove(f->path(), ec);
    }
    ec.clear();
    const fs::path record = it->path() / kJobRecordName;
    if (!fs::exists(record, ec)) {
      out.orphans.push_back(it->path());
      continue;
    }
    const auto size = fs::file_size(record, ec);
    if (ec || size > kMaxField * 3) {
      out.warnings.push_back(record.string() + ": skipped: " + (ec ? "cannot be read (" + ec.message() + ")" : "too large for a job record"));
      out.orphans.push_back(it->path());
      ec.clear();
      continue;
    }
    std::ifstream in(record, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string why;
    std::optional<JobEntry> entry = in.bad() ? std::nullopt : decode_job_entry(bytes, &why);
    if (in.bad()) why = "cannot be read";
    if (entry && entry->job.job_id() != name) {
      why = "it names job '" + entry->job.job_id() + "', not its directory's";
      entry.reset();
    }
    if (!entry) {
      out.warnings.push_back(record.string() + ": skipped: " + why);
      out.orphans.push_back(it->path());
      continue;
    }
    out.jobs.push_back(std::move(*entry));
  }
  if (ec) out.warnings.push_back(results_dir.string() + ": cannot be listed (" + ec.message() + ")");
  return out;
}

ResultsDirLock::ResultsDirLock(const fs::path& results_dir) {
  const fs::path path = results_dir / ".anacald.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    core::fail(ErrorCode::kPermissionDenied, "results_dir " + results_dir.string() + ": cannot create the lock file " +
                                                 path.string() + " (" + std::strerror(errno) + ")");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      core::fail(ErrorCode::kFailedPrecondition, "results_dir " + results_dir.string() +
                                                     ": in use by another anacald; give each daemon its own --results-dir");
    core::fail(ErrorCode::kInternal, "results_dir " + results_dir.string() + ": cannot lock " + path.string() + " (" +
                                         std::strerror(err) + ")");
  }
}

ResultsDirLock::~ResultsDirLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace anacal::server
