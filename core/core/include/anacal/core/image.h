#pragma once
// A dense 2-D image, row-major [y][x]: x is the column (fast index), pixel (x, y) = (i, j) is
// element j * nx + i, with pixel centres on integer 0-based coordinates.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace anacal::core {

// A hint for a new buffer of `bytes` bytes before its first touch: back it with transparent huge
// pages where the kernel allows them (madvise). Faulting in 4 KiB pages one by one costs ~10 ms per
// 1 MB in a VM (Firecracker here: 1.3-1.5 s of wall time, most of it outside the process's CPU
// time, for a 128 MB image); with 2 MiB pages it is ~0.05 s. Small buffers and failures are ignored.
void advise_large_buffer(void* data, std::size_t bytes) noexcept;

template <typename T>
class Image {
 public:
  Image() = default;
  Image(std::int64_t nx, std::int64_t ny, T fill = T{}) : nx_(nx), ny_(ny) {
    const auto n = static_cast<std::size_t>(nx * ny);
    data_.reserve(n);  // allocated, not yet touched
    advise_large_buffer(data_.data(), n * sizeof(T));
    data_.assign(n, fill);
  }

  std::int64_t nx() const noexcept { return nx_; }
  std::int64_t ny() const noexcept { return ny_; }
  std::size_t size() const noexcept { return data_.size(); }
  bool empty() const noexcept { return data_.empty(); }

  T& operator()(std::int64_t y, std::int64_t x) { return data_[static_cast<std::size_t>(y * nx_ + x)]; }
  const T& operator()(std::int64_t y, std::int64_t x) const {
    return data_[static_cast<std::size_t>(y * nx_ + x)];
  }
  T* data() noexcept { return data_.data(); }
  const T* data() const noexcept { return data_.data(); }
  std::vector<T>& values() noexcept { return data_; }
  const std::vector<T>& values() const noexcept { return data_; }

 private:
  std::int64_t nx_ = 0;
  std::int64_t ny_ = 0;
  std::vector<T> data_;
};

using ImageD = Image<double>;
using ImageF = Image<float>;

}  // namespace anacal::core
