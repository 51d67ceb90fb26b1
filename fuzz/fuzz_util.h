#pragma once
// Shared by the fuzz targets: the input bytes as a file CFITSIO can open (memfd, named
// /proc/self/fd/N, so nothing touches the disk), and the rule that core::Error is an expected
// outcome while anything else escapes and is reported by libFuzzer as a crash.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "anacal/core/error.h"

namespace anacal::fuzz {

class MemFile {
 public:
  MemFile(const std::uint8_t* data, std::size_t size) {
    fd_ = ::memfd_create("anacal-fuzz", MFD_CLOEXEC);
    if (fd_ < 0) throw std::runtime_error("memfd_create failed");
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd_, data + done, size - done);
      if (n <= 0) throw std::runtime_error("write to memfd failed");
      done += static_cast<std::size_t>(n);
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;
  ~MemFile() { ::close(fd_); }
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

// Runs `fn`; a core::Error is an expected rejection of bad input.
template <typename Fn>
void expect_only_core_errors(Fn&& fn) {
  try {
    fn();
  } catch (const core::Error&) {
  }
}

}  // namespace anacal::fuzz
