#pragma once
// The PSF the measurement uses, from the observation settings: an analytic model rendered with
// the pixel ('auto') on an npix x npix grid centred at (npix/2, npix/2) and normalised to sum 1,
// or a PSF image read from FITS and prepared the same way.
#include <memory>
#include <string>

#include "anacal/config/settings.h"
#include "anacal/psf/profile.h"
#include "anacal/psf/psf_image.h"

namespace anacal::psf {

// moffat / gaussian -> a profile; kInvalidArgument for model = image or an unknown model.
std::unique_ptr<Profile> make_profile(const config::PsfSettings& settings);

struct PsfProduct {
  PreparedPsf psf;
  std::string description;  // e.g. "moffat fwhm=0.8 beta=2.5 auto 64x64 @0.2" or "image psf.fits[0]"
  std::string sha256;       // of the prepared float64 pixels (little-endian), for provenance
};

PsfProduct make_psf_image(const config::PsfSettings& settings, int npix, double pixel_scale);

}  // namespace anacal::psf
