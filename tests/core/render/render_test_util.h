#pragma once
// Shared helpers for the renderer tests: reference paths, the GalSim manifest, stamp moments and
// peak-relative differences.
#include <memory>

#include "anacal/psf/moffat.h"
#include "reference_images.h"

namespace anacal::render::testing {

using anacal::testing::galsim_manifest;
using anacal::testing::max_rel_peak_diff;
using anacal::testing::Moments;
using anacal::testing::moments;
using anacal::testing::peak;
using anacal::testing::read_reference;
using anacal::testing::reference_path;

// The reference PSF: untruncated Moffat beta 2.5, FWHM 0.8".
inline std::shared_ptr<const psf::Profile> reference_psf() {
  return std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8));
}

}  // namespace anacal::render::testing
