#include "anacal/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "anacal/core/error.h"

namespace anacal::io {
namespace {

using core::ErrorCode;

std::atomic<unsigned> g_counter{0};

bool exists(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

[[noreturn]] void already_exists(const std::string& path) {
  core::fail(ErrorCode::kAlreadyExists, path + ": output file exists (overwrite not requested)");
}

}  // namespace

AtomicOutput::AtomicOutput(std::string final_path, bool overwrite)
    : final_path_(std::move(final_path)), overwrite_(overwrite) {
  if (final_path_.empty()) core::fail(ErrorCode::kInvalidArgument, "empty output path");
  const auto slash = final_path_.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : final_path_.substr(0, slash));
  const std::string base = slash == std::string::npos ? final_path_ : final_path_.substr(slash + 1);
  if (base.empty() || base == "." || base == "..")
    core::fail(ErrorCode::kInvalidArgument, final_path_ + ": output path names a directory");

  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    core::fail(ErrorCode::kNotFound, final_path_ + ": output directory '" + dir + "' does not exist");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    core::fail(ErrorCode::kPermissionDenied, final_path_ + ": output directory '" + dir + "' is not writable");
  if (::stat(final_path_.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) core::fail(ErrorCode::kAlreadyExists, final_path_ + ": is a directory");
    if (!overwrite_) already_exists(final_path_);
  }
  // Hidden, same directory (rename stays atomic), unique per process and call.
  const std::string stem = (dir == "/" ? "/" : dir + "/") + "." + base + ".tmp." + std::to_string(::getpid()) + ".";
  do {
    temp_path_ = stem + std::to_string(g_counter.fetch_add(1));
  } while (exists(temp_path_));
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) ::unlink(temp_path_.c_str());
}

void AtomicOutput::commit() {
  if (committed_) return;
  if (!exists(temp_path_))
    core::fail(ErrorCode::kInternal, final_path_ + ": temporary file " + temp_path_ + " vanished before commit");
  if (overwrite_) {
    if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0)
      core::fail(ErrorCode::kPermissionDenied,
                 final_path_ + ": cannot rename temporary file into place (" + std::strerror(errno) + ")");
    committed_ = true;
    return;
  }
  // No-clobber rename: another writer may have created the file since the constructor checked.
  if (::renameat2(AT_FDCWD, temp_path_.c_str(), AT_FDCWD, final_path_.c_str(), RENAME_NOREPLACE) == 0) {
    committed_ = true;
    return;
  }
  int err = errno;
  if (err == EEXIST) already_exists(final_path_);
  if (err == EINVAL || err == ENOSYS || err == ENOTSUP) {
    // File systems without RENAME_NOREPLACE: a hard link fails if the target exists.
    if (::link(temp_path_.c_str(), final_path_.c_str()) == 0) {
      ::unlink(temp_path_.c_str());
      committed_ = true;
      return;
    }
    err = errno;
    if (err == EEXIST) already_exists(final_path_);
    if (err == EPERM || err == ENOTSUP) {  // no hard links either: check, then rename
      if (exists(final_path_)) already_exists(final_path_);
      if (::rename(temp_path_.c_str(), final_path_.c_str()) == 0) {
        committed_ = true;
        return;
      }
      err = errno;
    }
  }
  core::fail(ErrorCode::kPermissionDenied,
             final_path_ + ": cannot rename temporary file into place (" + std::strerror(err) + ")");
}

}  // namespace anacal::io
