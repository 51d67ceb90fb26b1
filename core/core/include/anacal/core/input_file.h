#pragma once
// An input file opened for reading and checked to be a regular file on the opened descriptor
// (fstat, so nothing can swap the name between check and read). FIFOs, devices (/dev/zero),
// sockets and directories are refused before any byte is read: they never end or block on open.
// Reads are bounded by the size at open, so a file that grows cannot keep a reader busy.
#include <cstddef>
#include <cstdint>
#include <stop_token>
#include <string>

namespace anacal::core {

class InputFile {
 public:
  // kNotFound (missing), kPermissionDenied (unreadable), kInvalidArgument (not a regular file, or a
  // name too long), each naming `path`; `what` ("image", "noise image", ...) prefixes the message.
  explicit InputFile(const std::string& path, const std::string& what = "");
  ~InputFile();
  InputFile(InputFile&& other) noexcept;
  InputFile& operator=(InputFile&& other) noexcept;
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& path() const { return path_; }
  int fd() const { return fd_; }
  std::int64_t size() const { return size_; }  // at open; reads never go past it
  std::uint64_t device() const { return device_; }
  std::uint64_t inode() const { return inode_; }

  // Whether the file's first bytes are `prefix` (read without moving the position).
  bool starts_with(const std::string& prefix) const;

  // Reads up to `max` bytes at the current position, never past size(); returns 0 at the end.
  // kDataLoss if the file ends (was truncated) before size() bytes.
  std::size_t read(void* buffer, std::size_t max);
  // The rest of the file, from the current position to size(), as bytes in a string (small text
  // files: settings, layouts, ECSV catalogues).
  std::string read_rest();

 private:
  std::string path_;
  int fd_ = -1;
  std::int64_t size_ = 0, offset_ = 0;
  std::uint64_t device_ = 0, inode_ = 0;
};

// The SHA-256 of the file's first size() bytes, read from its current position. kCancelled as soon
// as `stop` is requested (checked between 1 MiB reads).
std::string sha256_hex(InputFile& file, std::stop_token stop = {});

}  // namespace anacal::core
