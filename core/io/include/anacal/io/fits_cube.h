#pragma once
// 3-D FITS images (NAXIS = 3) read as a stack of 2-D planes: numpy's cube[c, y, x], FITS
// NAXIS1 = x, NAXIS2 = y, NAXIS3 = c. Used for PSF grids (one PSF image per cell). The same
// refusals as read_image (fits_image.h): missing or non-FITS files, truncated data, bad
// BSCALE/BZERO, the pixel limit; NaN/Inf planes are left to the caller, which names the plane.
#include <cstdint>
#include <string>
#include <vector>

#include "anacal/core/image.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/header.h"

namespace anacal::io {

struct FitsCube {
  std::vector<core::ImageD> planes;  // planes[c] is [y][x]
  Header header;                     // the HDU's non-structural keywords
  int hdu_index = 0;
  int bitpix = 0;
};

// The first HDU holding a 3-D image (or the selected one, which must be 3-D: kFailedPrecondition
// otherwise, as for 2-D images). A 2-D image is refused too: a cube of one plane must say NAXIS3 = 1.
FitsCube read_image_cube(const std::string& path, const HduSelector& hdu = HduSelector::first_image(),
                         std::int64_t max_pixels = kDefaultMaxPixels);

}  // namespace anacal::io
