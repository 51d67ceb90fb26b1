#include "anacal/pipeline/observation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/io/fits_image.h"
#include "anacal/wcs/wcs.h"

namespace anacal::pipeline {
namespace {

using core::ErrorCode;

std::string relative(double a, double b) { return core::format_significant(std::fabs(a / b - 1.0), 3); }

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
                                        const core::Image<std::uint8_t>* masked, const ImageWcs* image_wcs) {
  ResolvedObservation r;
  const auto header_scale = header.get_double("PIXSCALE");
  if (image_wcs && image_wcs->wcs) {
    // The WCS's local scale at the image centre; an explicit value must agree with it.
    const double from_wcs = image_wcs->centre.pixel_scale;
    auto check_agrees = [&](double given, const std::string& what) {
      if (std::fabs(given / from_wcs - 1.0) > kPixelScaleAgreementTolerance)
        core::fail(ErrorCode::kInvalidArgument,
                   image_name + ": " + what + " = " + core::format_significant(given, 9) +
                       " arcsec disagrees with the WCS pixel scale at the image centre, " +
                       core::format_significant(from_wcs, 9) + " arcsec (relative " + relative(given, from_wcs) +
                       ", tolerance " + core::format_significant(kPixelScaleAgreementTolerance, 3) +
                       "); drop it, fix the header, or give --ignore-wcs to use it without the WCS");
    };
    if (header_scale) check_agrees(*header_scale, "the header's PIXSCALE");
    if (settings.pixel_scale) {
      check_agrees(*settings.pixel_scale, "--pixel-scale (observation.pixel_scale)");
      r.pixel_scale = *settings.pixel_scale;
      r.pixel_scale_source = "settings (agrees with the WCS)";
    } else {
      r.pixel_scale = from_wcs;
      r.pixel_scale_source = "WCS Jacobian at the image centre";
    }
  } else if (settings.pixel_scale) {
    r.pixel_scale = *settings.pixel_scale;
    r.pixel_scale_source = "settings";
  } else if (header_scale) {
    r.pixel_scale = *header_scale;
    r.pixel_scale_source = "header PIXSCALE";
  } else if (image_wcs && image_wcs->status.rfind("ignored", 0) == 0) {
    core::fail(ErrorCode::kInvalidArgument,
               image_name + ": no pixel scale: --ignore-wcs leaves PIXSCALE or --pixel-scale, and neither is given");
  } else if (wcs::Wcs::has_wcs_cards(header)) {
    core::fail(ErrorCode::kInvalidArgument,
               image_name + ": no pixel scale: the header has WCS cards (CD, PC, CDELT or CRPIX) but no celestial axes "
                            "(CTYPE1/2 = 'RA---TAN'/'DEC--TAN' or another projection), so their units are unknown; "
                            "give --pixel-scale or a celestial WCS");
  } else {
    core::fail(ErrorCode::kInvalidArgument,
               image_name + ": no pixel scale: the header has no celestial WCS and no PIXSCALE; give --pixel-scale");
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
