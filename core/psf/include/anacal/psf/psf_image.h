#pragma once
// A PSF given as an image (e.g. psf.fits): normalised to unit sum and placed with its centre on
// pixel index (N/2, N/2) of an N x N grid, cropped or zero-padded symmetrically, as the FPFS
// measurement requires (docs/design/fpfs.md §2, pitfall 8).
#include <string>

#include "anacal/core/image.h"

namespace anacal::psf {

struct PreparedPsf {
  core::ImageD image;     // N x N, sum 1, centre at (N/2, N/2)
  double input_sum = 0;   // sum before normalisation
  int input_centre_x = 0;  // pixel of the input that was moved to N/2
  int input_centre_y = 0;
  double centroid_x = 0;  // flux-weighted centroid of the result (for diagnostics)
  double centroid_y = 0;
  double cropped_flux_fraction = 0;  // |flux| outside the N x N window / total |flux|
};

// The input centre is pixel (nx/2, ny/2) (AnaCal's convention; 24 for xlens' 49 x 49 stamps); it
// moves to (N/2, N/2) by an integer shift, and the N x N result is divided by its own sum.
// Errors (kInvalidArgument): empty image, non-finite pixels, sum <= 0 (of the input or of the
// window), input or output size < 8.
PreparedPsf prepare_psf_image(const core::ImageD& raw, int size = 64);

}  // namespace anacal::psf
