#include "band_fft.h"

#include <fftw3.h>

#include <map>
#include <memory>
#include <string>

#include "anacal/core/error.h"
#include "anacal/core/fft.h"

namespace anacal::render::detail {

BandInverse::BandInverse(int n) : n_(n) {
  if (n < 2 || n % 2 != 0) core::fail(core::ErrorCode::kInvalidArgument, "BandInverse: n must be even, got " + std::to_string(n));
  core::FftwArray<std::complex<double>> half(static_cast<std::size_t>(n) * nkx());
  core::FftwArray<double> real(static_cast<std::size_t>(n));
  auto* c = reinterpret_cast<fftw_complex*>(half.data());
  const int size[1] = {n};
  // In place, column j: elements j, j + nkx, ... (stride nkx, consecutive columns 1 apart).
  columns_plan_ = fftw_plan_many_dft(1, size, nkx(), c, nullptr, nkx(), 1, c, nullptr, nkx(), 1, FFTW_BACKWARD, FFTW_ESTIMATE);
  row_plan_ = fftw_plan_dft_c2r_1d(n, c, real.data(), FFTW_ESTIMATE);
  if (!columns_plan_ || !row_plan_) core::fail(core::ErrorCode::kInternal, "FFTW could not plan the " + std::to_string(n) + "-point band inverse");
}

BandInverse::~BandInverse() {
  std::lock_guard lock(core::fftw_planner_mutex());
  fftw_destroy_plan(static_cast<fftw_plan>(columns_plan_));
  fftw_destroy_plan(static_cast<fftw_plan>(row_plan_));
}

const BandInverse& BandInverse::get(int n) {
  static std::map<int, std::unique_ptr<BandInverse>> cache;  // plans live for the process
  std::lock_guard lock(core::fftw_planner_mutex());
  auto& slot = cache[n];
  if (!slot) slot.reset(new BandInverse(n));
  return *slot;
}

void BandInverse::columns(std::complex<double>* half) const {
  auto* c = reinterpret_cast<fftw_complex*>(half);
  fftw_execute_dft(static_cast<fftw_plan>(columns_plan_), c, c);
}

void BandInverse::row(std::complex<double>* row_in, double* row_out) const {
  fftw_execute_dft_c2r(static_cast<fftw_plan>(row_plan_), reinterpret_cast<fftw_complex*>(row_in), row_out);
}

}  // namespace anacal::render::detail
