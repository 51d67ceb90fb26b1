#pragma once
// The inverse 2-D FFT of a half plane when only a band of output rows is needed (a stamp of N
// rows out of an n x n grid): n-point complex transforms down every kx column, then a 1-D c2r
// transform for each wanted row only. Same result as core::Fft2D::inverse up to round-off, in
// ~60% of its time for the usual 48-row stamps on a 128 grid.
//
// Plans come from FFTW_ESTIMATE (deterministic) and are cached per size. FFTW's planner is not
// thread-safe: planning here holds core::fftw_planner_mutex(), the process-wide lock that
// core::Fft2D plans under too.
#include <complex>
#include <mutex>

namespace anacal::render::detail {

class BandInverse {
 public:
  // Cached plans for an n x n grid (n even). Thread-safe.
  static const BandInverse& get(int n);

  ~BandInverse();  // destroys the plans (the cache lives until exit)
  BandInverse(const BandInverse&) = delete;
  BandInverse& operator=(const BandInverse&) = delete;
  int n() const { return n_; }
  int nkx() const { return n_ / 2 + 1; }
  // In place on `half` (n rows of nkx values, row-major, FFTW-aligned): the complex transform
  // along ky of every column. Unnormalised, e^{+i k y}.
  void columns(std::complex<double>* half) const;
  // One output row from a column-transformed row: `row_in` (nkx values, FFTW-aligned, destroyed)
  // -> `row_out` (n reals, FFTW-aligned). Unnormalised, e^{+i k x}.
  void row(std::complex<double>* row_in, double* row_out) const;

 private:
  explicit BandInverse(int n);
  int n_;
  void* columns_plan_;
  void* row_plan_;
};

}  // namespace anacal::render::detail
