#include "anacal/psf/profile.h"

#include "anacal/core/error.h"

namespace anacal::psf {

double Profile::xvalue(double, double) const {
  core::fail(core::ErrorCode::kUnimplemented, describe() + ": no real-space (x) form; draw it by FFT");
}

}  // namespace anacal::psf
