#include "anacal/psf/psf_image.h"

#include <cmath>
#include <sstream>
#include <utility>

#include "anacal/core/error.h"

namespace anacal::psf {
namespace {

constexpr int kMinSize = 8;

[[noreturn]] void invalid(const std::string& what) {
  core::fail(core::ErrorCode::kInvalidArgument, "PSF image: " + what);
}

}  // namespace

PreparedPsf prepare_psf_image(const core::ImageD& raw, int size) {
  if (size < kMinSize) invalid("output size must be at least " + std::to_string(kMinSize) + ", got " + std::to_string(size));
  if (raw.empty()) invalid("the image is empty");
  if (raw.nx() < kMinSize || raw.ny() < kMinSize) {
    std::ostringstream msg;
    msg << "the image is " << raw.nx() << "x" << raw.ny() << " pixels; at least " << kMinSize << "x" << kMinSize << " is needed";
    invalid(msg.str());
  }
  std::size_t nonfinite = 0;
  double sum = 0, abs_sum = 0;
  for (double v : raw.values()) {
    if (!std::isfinite(v)) {
      ++nonfinite;
      continue;
    }
    sum += v;
    abs_sum += std::abs(v);
  }
  if (nonfinite > 0) invalid(std::to_string(nonfinite) + " non-finite (NaN/Inf) pixels");
  if (!(sum > 0)) {
    std::ostringstream msg;
    msg << "pixel sum must be > 0, got " << sum;
    invalid(msg.str());
  }

  PreparedPsf out;
  out.input_sum = sum;
  out.input_centre_x = static_cast<int>(raw.nx() / 2);
  out.input_centre_y = static_cast<int>(raw.ny() / 2);
  // Output pixel (i, j) takes input pixel (i - N/2 + cx, j - N/2 + cy): an integer shift that
  // zero-pads or crops about the centre (49 -> 64 pads 8 before and 7 after).
  const long long dx = out.input_centre_x - size / 2, dy = out.input_centre_y - size / 2;
  core::ImageD image(size, size);
  double kept = 0, kept_abs = 0;
  for (int j = 0; j < size; ++j) {
    const long long y = j + dy;
    if (y < 0 || y >= raw.ny()) continue;
    for (int i = 0; i < size; ++i) {
      const long long x = i + dx;
      if (x < 0 || x >= raw.nx()) continue;
      const double v = raw(y, x);
      image(j, i) = v;
      kept += v;
      kept_abs += std::abs(v);
    }
  }
  if (!(kept > 0)) {
    std::ostringstream msg;
    msg << "pixel sum inside the " << size << "x" << size << " window must be > 0, got " << kept;
    invalid(msg.str());
  }
  out.cropped_flux_fraction = abs_sum > 0 ? (abs_sum - kept_abs) / abs_sum : 0.0;
  if (out.cropped_flux_fraction < 0) out.cropped_flux_fraction = 0;

  double mx = 0, my = 0;
  for (int j = 0; j < size; ++j) {
    for (int i = 0; i < size; ++i) {
      double& v = image(j, i);
      v /= kept;
      mx += v * i;
      my += v * j;
    }
  }
  out.centroid_x = mx;
  out.centroid_y = my;
  out.image = std::move(image);
  return out;
}

}  // namespace anacal::psf
