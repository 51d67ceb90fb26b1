#include "anacal/psf/psf_model.h"

#include "anacal/core/error.h"

namespace anacal::psf {

ConstantPsf::ConstantPsf(core::ImageD image) : image_(std::move(image)) {
  if (image_.nx() == 0 || image_.nx() != image_.ny())
    core::fail(core::ErrorCode::kInvalidArgument, "a constant PSF model needs a square, non-empty image");
}

}  // namespace anacal::psf
