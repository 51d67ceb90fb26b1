#pragma once
// Shared helpers for the PSF tests (tests/support/reference_images.h).
#include "reference_images.h"

namespace anacal::psf::testing {

using anacal::testing::galsim_manifest;
using anacal::testing::max_rel_peak_diff;
using anacal::testing::Moments;
using anacal::testing::moments;
using anacal::testing::peak;
using anacal::testing::read_reference;
using anacal::testing::reference_path;
using anacal::testing::sum;

}  // namespace anacal::psf::testing
