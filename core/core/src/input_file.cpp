#include "anacal/core/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"

namespace anacal::core {
namespace {

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

}  // namespace

InputFile::InputFile(const std::string& path, const std::string& what) : path_(path) {
  const std::string name = what.empty() ? path : what + " " + path;
  if (path.empty()) fail(ErrorCode::kInvalidArgument, (what.empty() ? std::string("input") : what) + ": empty path");
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer, for ever.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd_ < 0) {
    const int err = errno;
    if (err == ENOENT || err == ENOTDIR) fail(ErrorCode::kNotFound, name + ": cannot be read: " + std::strerror(err));
    if (err == ENAMETOOLONG || err == ELOOP)
      fail(ErrorCode::kInvalidArgument, name + ": bad path: " + std::strerror(err));
    fail(ErrorCode::kPermissionDenied, name + ": cannot be read: " + std::strerror(err));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    fail(ErrorCode::kPermissionDenied, name + ": cannot be read: " + std::strerror(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    fail(ErrorCode::kInvalidArgument, name + ": is " + std::string(kind_of(st.st_mode)) + "; inputs must be regular files");
  }
  const int flags = ::fcntl(fd_, F_GETFL);
  if (flags >= 0) (void)::fcntl(fd_, F_SETFL, flags & ~O_NONBLOCK);
  size_ = static_cast<std::int64_t>(st.st_size);
  device_ = static_cast<std::uint64_t>(st.st_dev);
  inode_ = static_cast<std::uint64_t>(st.st_ino);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

InputFile::InputFile(InputFile&& o) noexcept
    : path_(std::move(o.path_)), fd_(std::exchange(o.fd_, -1)), size_(o.size_), offset_(o.offset_),
      device_(o.device_), inode_(o.inode_) {}

InputFile& InputFile::operator=(InputFile&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(o.path_);
    fd_ = std::exchange(o.fd_, -1);
    size_ = o.size_;
    offset_ = o.offset_;
    device_ = o.device_;
    inode_ = o.inode_;
  }
  return *this;
}

bool InputFile::starts_with(const std::string& prefix) const {
  if (static_cast<std::int64_t>(prefix.size()) > size_) return false;
  std::string head(prefix.size(), '\0');
  std::size_t got = 0;
  while (got < head.size()) {
    const ssize_t n = ::pread(fd_, head.data() + got, head.size() - got, static_cast<off_t>(got));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    got += static_cast<std::size_t>(n);
  }
  return head == prefix;
}

std::size_t InputFile::read(void* buffer, std::size_t max) {
  const std::int64_t left = size_ - offset_;
  if (left <= 0 || max == 0) return 0;
  const std::size_t want = static_cast<std::size_t>(std::min<std::int64_t>(left, static_cast<std::int64_t>(max)));
  for (;;) {
    const ssize_t n = ::read(fd_, buffer, want);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(ErrorCode::kDataLoss, path_ + ": read error: " + std::strerror(errno));
    if (n == 0)
      fail(ErrorCode::kDataLoss, path_ + ": the file ended after " + std::to_string(offset_) + " of its " +
                                     std::to_string(size_) + " bytes (truncated while being read)");
    offset_ += n;
    return static_cast<std::size_t>(n);
  }
}

std::string sha256_hex(InputFile& file, std::stop_token stop) {
  Sha256 h;
  std::vector<char> buf(1 << 20);
  for (;;) {
    if (stop.stop_requested()) fail(ErrorCode::kCancelled, file.path() + ": checksum cancelled");
    const std::size_t n = file.read(buf.data(), buf.size());
    if (n == 0) break;
    h.update(buf.data(), n);
  }
  return h.hex_digest();
}

std::string InputFile::read_rest() {
  std::string text(static_cast<std::size_t>(std::max<std::int64_t>(0, size_ - offset_)), '\0');
  std::size_t got = 0;
  while (got < text.size()) {
    const std::size_t n = read(text.data() + got, text.size() - got);
    if (n == 0) break;
    got += n;
  }
  text.resize(got);
  return text;
}

}  // namespace anacal::core
