#include "anacal/core/version.h"

#include <fftw3.h>

#include "anacal/core/build_info.h"

namespace anacal::core {

std::string product_version() { return ANACAL_VERSION_STRING; }
std::string git_revision() { return ANACAL_GIT_SHA; }
std::string fftw_library_version() { return ::fftw_version; }

}  // namespace anacal::core
