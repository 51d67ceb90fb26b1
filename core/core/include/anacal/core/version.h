#pragma once
// Product identity and the versions of the numerical libraries the core links.
#include <string>

namespace anacal::core {

std::string product_version();  // e.g. "0.1.0"
std::string git_revision();      // short SHA, "-dirty" when the tree had changes, or "unknown"
std::string fftw_library_version();  // FFTW's own version string, e.g. "fftw-3.3.10-sse2-avx"

// The shear and pixel conventions, stated verbatim in every FITS header and in ServerInfo.
inline constexpr const char* kPixelConvention = "0-based, pixel centres on integers, [y][x] row-major";
inline constexpr const char* kShearConvention =
    "g1>0 stretches along x (column), g2>0 along x=y; eT=-(e1 cos2phi+e2 sin2phi), "
    "eX=e1 sin2phi-e2 cos2phi";

}  // namespace anacal::core
