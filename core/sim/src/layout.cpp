#include <cmath>
#include <string>

#include "anacal/sim/layout.h"

namespace anacal::sim {

void validate_layout(const LayoutOptions& o) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) core::fail(core::ErrorCode::kInvalidArgument, "layout: " + what);
  };
  require(o.nx > 0 && o.ny > 0, "image size must be positive");
  require(o.pixel_scale > 0 && std::isfinite(o.pixel_scale), "pixel_scale must be > 0");
  require(o.extend_ratio >= 1 && o.extend_ratio < 10, "extend_ratio must be in [1, 10)");
  require(o.density_arcmin2 >= 0 && o.density_arcmin2 < 1e5, "density must be in [0, 1e5) per arcmin^2");
  if (o.kind == LayoutKind::kGrid || o.kind == LayoutKind::kHex)
    require(o.spacing_arcsec > 0 && std::isfinite(o.spacing_arcsec), "grid spacing must be > 0");
}

std::int64_t sampling_side_pixels(const LayoutOptions& o) {
  return static_cast<std::int64_t>(std::ceil(static_cast<double>(std::max(o.nx, o.ny)) * o.extend_ratio));
}

double log_factorial(std::int64_t k) { return std::lgamma(static_cast<double>(k) + 1.0); }

}  // namespace anacal::sim
