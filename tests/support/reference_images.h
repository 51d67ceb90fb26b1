#pragma once
// Test helpers shared by the PSF and renderer suites: reference paths, the GalSim manifest,
// stamp moments (the manifest's definitions) and peak-relative pixel differences.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "anacal/core/image.h"
#include "anacal/io/fits_image.h"

namespace anacal::testing {

inline std::string reference_path(const std::string& relative) { return std::string(ANACAL_REFERENCE_DIR) + "/" + relative; }

inline core::ImageD read_reference(const std::string& relative) { return io::read_image(reference_path(relative)).pixels; }

inline nlohmann::json galsim_manifest() {
  std::ifstream in(reference_path("galsim/manifest.json"));
  return nlohmann::json::parse(in);
}

struct Moments {
  double sum = 0, cx = 0, cy = 0, qxx = 0, qyy = 0, qxy = 0;
};

// Flux-weighted centroid and central second moments in pixel units.
inline Moments moments(const core::ImageD& image) {
  Moments m;
  for (std::int64_t j = 0; j < image.ny(); ++j)
    for (std::int64_t i = 0; i < image.nx(); ++i) {
      const double v = image(j, i);
      m.sum += v;
      m.cx += v * i;
      m.cy += v * j;
    }
  m.cx /= m.sum;
  m.cy /= m.sum;
  for (std::int64_t j = 0; j < image.ny(); ++j)
    for (std::int64_t i = 0; i < image.nx(); ++i) {
      const double v = image(j, i), dx = i - m.cx, dy = j - m.cy;
      m.qxx += v * dx * dx;
      m.qyy += v * dy * dy;
      m.qxy += v * dx * dy;
    }
  m.qxx /= m.sum;
  m.qyy /= m.sum;
  m.qxy /= m.sum;
  return m;
}

inline double peak(const core::ImageD& image) {
  return *std::max_element(image.values().begin(), image.values().end());
}

// max |a - b| / max(b); the images must have the same shape.
inline double max_rel_peak_diff(const core::ImageD& a, const core::ImageD& b) {
  double worst = 0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(a.values()[k] - b.values()[k]));
  return worst / peak(b);
}

inline double sum(const core::ImageD& image) {
  double s = 0;
  for (double v : image.values()) s += v;
  return s;
}

}  // namespace anacal::testing
