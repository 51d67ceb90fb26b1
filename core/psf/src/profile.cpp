#include "anacal/psf/profile.h"

#include "anacal/core/error.h"

namespace anacal::psf {

void Profile::add_k(const KLine& line, double scale, std::complex<double>* out) const {
  for (int i = 0; i < line.n; ++i) out[i] += scale * kvalue(line.kx0 + i * line.dkx, line.ky0 + i * line.dky);
}

void Profile::add_k_real(const KLine& line, double scale, double* out) const {
  if (!real_k()) core::fail(core::ErrorCode::kInternal, describe() + ": add_k_real on a profile whose F(k) is complex");
  for (int i = 0; i < line.n; ++i) out[i] += scale * kvalue(line.kx0 + i * line.dkx, line.ky0 + i * line.dky).real();
}

double Profile::xvalue(double, double) const {
  core::fail(core::ErrorCode::kUnimplemented, describe() + ": no real-space (x) form; draw it by FFT");
}

}  // namespace anacal::psf
