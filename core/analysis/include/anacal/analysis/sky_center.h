#pragma once
// A lens centre given on the sky (`--center-radec RA,DEC`) as the pixel centre the profile uses:
// converted with the celestial WCS that `anacal-cli measure` stores in each catalogue's header (the
// image's cards). Every catalogue must place the centre on the same pixel (one pixel frame for the
// stack); catalogues without a WCS, or whose WCS disagree, are kInvalidArgument naming the file.
#include <string>
#include <vector>

#include "anacal/analysis/tangential.h"
#include "anacal/wcs/wcs.h"

namespace anacal::analysis {

// The centre's pixel in every catalogue must agree to this many pixels.
inline constexpr double kSkyCenterAgreementPixels = 1e-3;

LensCenter lens_center_from_radec(const std::vector<std::string>& catalogues, wcs::SkyPosition centre);

}  // namespace anacal::analysis
