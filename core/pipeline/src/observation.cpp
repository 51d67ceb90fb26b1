#include "anacal/pipeline/observation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/io/fits_image.h"

namespace anacal::pipeline {
namespace {

using core::ErrorCode;

std::string pixel_scale_origin(const io::Header& header) {
  if (header.contains("PIXSCALE")) return "header PIXSCALE";
  if (header.contains("CD1_1") || header.contains("CD2_2")) return "header CD matrix";
  return "header CDELT";
}

double median_in_place(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  double m = *mid;
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), mid));
  return m;
}

}  // namespace

double robust_noise_variance(const core::ImageD& image, const core::Image<std::uint8_t>* masked) {
  if (image.nx() < 2 || image.ny() < 1)
    core::fail(ErrorCode::kInvalidArgument, "cannot estimate the noise of an image narrower than 2 pixels");
  // Differences of disjoint pixel pairs are independent for white noise.
  std::vector<double> diff;
  diff.reserve(image.size() / 2);
  for (std::int64_t y = 0; y < image.ny(); ++y)
    for (std::int64_t x = 0; x + 1 < image.nx(); x += 2)
      if (!masked || ((*masked)(y, x) == 0 && (*masked)(y, x + 1) == 0)) diff.push_back(image(y, x + 1) - image(y, x));
  if (diff.empty())
    core::fail(ErrorCode::kInvalidArgument, "cannot estimate the noise variance: no unmasked pair of pixels; give --noise-variance");
  const double centre = median_in_place(diff);
  for (double& d : diff) d = std::fabs(d - centre);
  const double mad = median_in_place(diff);
  if (!(mad > 0))
    core::fail(ErrorCode::kInvalidArgument,
               "cannot estimate the noise variance: the image has no pixel-to-pixel scatter (noiseless?); "
               "give --noise-variance");
  const double sigma = 1.482602218505602 * mad / std::sqrt(2.0);
  return sigma * sigma;
}

ResolvedObservation resolve_observation(const config::ObservationSettings& settings, const io::Header& header,
                                        const core::ImageD& image, const std::string& image_name,
                                        const core::Image<std::uint8_t>* masked) {
  ResolvedObservation r;
  if (settings.pixel_scale) {
    r.pixel_scale = *settings.pixel_scale;
    r.pixel_scale_source = "settings";
  } else if (const auto scale = io::pixel_scale_arcsec(header)) {
    r.pixel_scale = *scale;
    r.pixel_scale_source = pixel_scale_origin(header);
  } else {
    core::fail(ErrorCode::kInvalidArgument,
               image_name + ": no pixel scale: the header has no PIXSCALE, CD matrix or CDELT; give --pixel-scale");
  }
  if (settings.noise_variance) {
    r.noise_variance = *settings.noise_variance;
    r.noise_variance_source = "settings";
  } else if (const auto v = header.get_double("NOISEVAR")) {
    r.noise_variance = *v;
    r.noise_variance_source = "header NOISEVAR";
  } else if (const auto v2 = header.get_double("VARIANCE")) {
    r.noise_variance = *v2;
    r.noise_variance_source = "header VARIANCE";
  } else {
    r.noise_variance = robust_noise_variance(image, masked);
    r.noise_variance_source = "estimated (MAD of pixel differences)";
    std::ostringstream w;
    w.precision(6);
    w << image_name << ": no noise variance given or in the header (NOISEVAR/VARIANCE); estimated "
      << r.noise_variance << " from the image";
    r.warnings.push_back(w.str());
  }
  if (!(r.noise_variance > 0) || !std::isfinite(r.noise_variance))
    core::fail(ErrorCode::kInvalidArgument, image_name + ": the noise variance (" + r.noise_variance_source +
                                                ") must be finite and > 0, got " + std::to_string(r.noise_variance));
  if (!(r.pixel_scale > 0) || !std::isfinite(r.pixel_scale))
    core::fail(ErrorCode::kInvalidArgument, image_name + ": the pixel scale (" + r.pixel_scale_source +
                                                ") must be finite and > 0");
  return r;
}

}  // namespace anacal::pipeline
