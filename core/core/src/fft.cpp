#include "anacal/core/fft.h"

#include <fftw3.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <new>
#include <string>
#include <utility>

#include "anacal/core/error.h"

namespace anacal::core {
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

template <typename T>
FftwArray<T>::FftwArray(std::size_t n) : data_(static_cast<T*>(fftw_malloc(sizeof(T) * std::max<std::size_t>(n, 1)))), size_(n) {
  if (!data_) throw std::bad_alloc();
  std::fill_n(data_, n, T{});
}

template <typename T>
FftwArray<T>& FftwArray<T>::operator=(FftwArray&& other) noexcept {
  if (this != &other) {
    fftw_free(data_);
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

template <typename T>
FftwArray<T>::~FftwArray() {
  fftw_free(data_);
}

template <typename T>
void FftwArray<T>::fill(const T& value) {
  std::fill_n(data_, size_, value);
}

template class FftwArray<double>;
template class FftwArray<std::complex<double>>;

Fft2D::Fft2D(int ny, int nx) : ny_(ny), nx_(nx) {
  if (nx < 2 || ny < 2) fail(ErrorCode::kInvalidArgument, "FFT size must be at least 2x2, got " + std::to_string(ny) + "x" + std::to_string(nx));
  FftwArray<double> real(real_size());
  FftwArray<std::complex<double>> half(half_size());
  auto* c = reinterpret_cast<fftw_complex*>(half.data());
  forward_plan_ = fftw_plan_dft_r2c_2d(ny, nx, real.data(), c, FFTW_ESTIMATE);
  inverse_plan_ = fftw_plan_dft_c2r_2d(ny, nx, c, real.data(), FFTW_ESTIMATE);
  if (!forward_plan_ || !inverse_plan_) fail(ErrorCode::kInternal, "FFTW could not plan a " + std::to_string(ny) + "x" + std::to_string(nx) + " transform");
}

Fft2D::~Fft2D() {
  std::lock_guard lock(fftw_planner_mutex());
  fftw_destroy_plan(static_cast<fftw_plan>(forward_plan_));
  fftw_destroy_plan(static_cast<fftw_plan>(inverse_plan_));
}

const Fft2D& Fft2D::get(int ny, int nx) {
  static std::map<std::pair<int, int>, std::unique_ptr<Fft2D>> cache;
  std::lock_guard lock(fftw_planner_mutex());
  auto& slot = cache[{ny, nx}];
  if (!slot) slot.reset(new Fft2D(ny, nx));
  return *slot;
}

void Fft2D::forward(const double* real, std::complex<double>* half) const {
  // FFTW's r2c does not modify its input; the const_cast only satisfies its C signature.
  fftw_execute_dft_r2c(static_cast<fftw_plan>(forward_plan_), const_cast<double*>(real),
                       reinterpret_cast<fftw_complex*>(half));
}

void Fft2D::inverse(std::complex<double>* half, double* real) const {
  fftw_execute_dft_c2r(static_cast<fftw_plan>(inverse_plan_), reinterpret_cast<fftw_complex*>(half), real);
}

}  // namespace anacal::core
