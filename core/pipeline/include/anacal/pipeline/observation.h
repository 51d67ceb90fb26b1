#pragma once
// Resolving what a measurement needs from the settings and the image itself: the pixel scale and
// the noise variance, each with where it came from (for logs and the catalogue header). The CLI
// and the server both use this, so `--local` and remote runs resolve inputs identically.
#include <cstdint>
#include <string>
#include <vector>

#include "anacal/config/settings.h"
#include "anacal/core/image.h"
#include "anacal/io/header.h"

namespace anacal::pipeline {

struct ResolvedObservation {
  double pixel_scale = 0;           // arcsec / pixel
  std::string pixel_scale_source;   // "settings", "header PIXSCALE", "header CD matrix", ...
  double noise_variance = 0;        // per pixel
  std::string noise_variance_source;  // "settings", "header NOISEVAR", "estimated (MAD)"
  std::vector<std::string> warnings;  // e.g. the variance had to be estimated
};

// Pixel scale: the settings' value, else the header's (PIXSCALE, CD matrix, CDELT); neither is a
// kInvalidArgument error that says how to give one. Noise variance: the settings' value, else the
// header keyword NOISEVAR or VARIANCE, else robust_noise_variance() with a warning.
// `masked` (optional, nonzero = masked): pixels the noise estimate leaves out.
ResolvedObservation resolve_observation(const config::ObservationSettings& settings, const io::Header& header,
                                        const core::ImageD& image, const std::string& image_name,
                                        const core::Image<std::uint8_t>* masked = nullptr);

// Robust per-pixel noise variance of an image with sources on a flat background: from the median
// absolute deviation of differences of horizontally adjacent pixels, which cancels smooth
// structure (sigma = 1.4826 MAD / sqrt(2)). Sources occupy a small fraction of a survey image and
// barely move the median. kInvalidArgument for images with fewer than 2x2 pixels or zero MAD.
// Pairs with a masked pixel (`masked` nonzero, same shape) are left out.
double robust_noise_variance(const core::ImageD& image, const core::Image<std::uint8_t>* masked = nullptr);

}  // namespace anacal::pipeline
