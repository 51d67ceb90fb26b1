#pragma once
// 2-D real <-> half-complex FFTs with FFTW. Plans are made once per (ny, nx) under a mutex (the
// FFTW planner is not thread-safe) and then executed concurrently on caller buffers (fftw_execute_*
// with new arrays is thread-safe). FFTW_ESTIMATE keeps results bit-for-bit reproducible.
#include <complex>
#include <cstddef>
#include <memory>
#include <mutex>

namespace anacal::core {

// The one lock around FFTW's planner (plan creation and destruction) for the whole process:
// every module that makes its own FFTW plans must hold it while planning.
std::mutex& fftw_planner_mutex();

// An FFTW-aligned array, as the new-array execute functions require.
template <typename T>
class FftwArray {
 public:
  FftwArray() = default;
  explicit FftwArray(std::size_t n);
  FftwArray(FftwArray&& other) noexcept : data_(other.data_), size_(other.size_) {
    other.data_ = nullptr;
    other.size_ = 0;
  }
  FftwArray& operator=(FftwArray&& other) noexcept;
  FftwArray(const FftwArray&) = delete;
  FftwArray& operator=(const FftwArray&) = delete;
  ~FftwArray();

  T* data() noexcept { return data_; }
  const T* data() const noexcept { return data_; }
  std::size_t size() const noexcept { return size_; }
  T& operator[](std::size_t i) noexcept { return data_[i]; }
  const T& operator[](std::size_t i) const noexcept { return data_[i]; }
  void fill(const T& value);

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

// Plans for a ny x nx real array and its half plane of ny x (nx/2 + 1) complex values, row-major,
// ky index j <-> frequency j for j < ny/2 and j - ny otherwise; kx index 0..nx/2. Unnormalised in
// both directions (inverse(forward(a)) = nx*ny*a).
class Fft2D {
 public:
  static const Fft2D& get(int ny, int nx);

  int nx() const noexcept { return nx_; }
  int ny() const noexcept { return ny_; }
  int nkx() const noexcept { return nx_ / 2 + 1; }
  std::size_t real_size() const noexcept { return static_cast<std::size_t>(nx_) * ny_; }
  std::size_t half_size() const noexcept { return static_cast<std::size_t>(nkx()) * ny_; }

  FftwArray<double> make_real() const { return FftwArray<double>(real_size()); }
  FftwArray<std::complex<double>> make_half() const { return FftwArray<std::complex<double>>(half_size()); }

  void forward(const double* real, std::complex<double>* half) const;
  // Overwrites `half` (FFTW's complex-to-real transforms destroy their input).
  void inverse(std::complex<double>* half, double* real) const;

  ~Fft2D();
  Fft2D(const Fft2D&) = delete;
  Fft2D& operator=(const Fft2D&) = delete;

 private:
  Fft2D(int ny, int nx);  // only get() plans, under the planner mutex
  int ny_, nx_;
  void* forward_plan_;
  void* inverse_plan_;
};

}  // namespace anacal::core
