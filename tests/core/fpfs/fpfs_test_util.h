#pragma once
// Shared helpers for the FPFS tests: reference data, the reference PSF estimator, synthetic
// Gaussian images.
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "anacal/core/image.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/io/fits_image.h"

namespace anacal::fpfs::testing {

inline std::string reference_path(const std::string& relative) {
  return std::string(ANACAL_REFERENCE_DIR) + "/fpfs/" + relative;
}

inline core::ImageD read_reference_image(const std::string& relative) {
  return io::read_image(reference_path(relative)).pixels;
}

struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name) const {
    for (std::size_t k = 0; k < names.size(); ++k)
      if (names[k] == name) return static_cast<int>(k);
    return -1;
  }
};

// A plain numeric CSV with a header line (the reference catalogues: %.17g values).
inline Csv read_csv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return csv;
  std::stringstream header(line);
  for (std::string cell; std::getline(header, cell, ',');) csv.names.push_back(cell);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

// Options for the reference datasets: default FpfsConfig, s = 0.2, V = 0.3549, zero point 30.
inline EstimatorOptions reference_options(const core::ImageD& psf) {
  EstimatorOptions opt;
  opt.psf = psf;
  opt.pixel_scale = 0.2;
  opt.noise_variance = 0.3549;
  opt.mag_zero = 30.0;
  return opt;
}

// Pixel-sampled 2-D Gaussian with covariance [[sxx, sxy], [sxy, syy]] (pixels^2), centred on
// (yc, xc), of total `flux` (the continuous integral; the sampled sum agrees for widths >~ 1 px).
inline void add_gaussian(core::ImageD& image, double yc, double xc, double sxx, double syy, double sxy, double flux) {
  const double det = sxx * syy - sxy * sxy;
  const double norm = flux / (2 * std::numbers::pi * std::sqrt(det));
  for (std::int64_t j = 0; j < image.ny(); ++j)
    for (std::int64_t i = 0; i < image.nx(); ++i) {
      const double x = i - xc, y = j - yc;
      const double q = (syy * x * x - 2 * sxy * x * y + sxx * y * y) / det;
      if (q < 80) image(j, i) += norm * std::exp(-0.5 * q);
    }
}

// Round Gaussian PSF of width sigma (pixels), sampled, centred on (N/2, N/2), sum 1.
inline core::ImageD gaussian_psf(int n, double sigma) {
  core::ImageD psf(n, n);
  add_gaussian(psf, n / 2, n / 2, sigma * sigma, sigma * sigma, 0, 1.0);
  double sum = 0;
  for (double v : psf.values()) sum += v;
  for (double& v : psf.values()) v /= sum;
  return psf;
}

}  // namespace anacal::fpfs::testing

namespace anacal::fpfs::testing {

// Covariance (pixels^2) of an elliptical Gaussian galaxy [sxx, syy, sxy] after the shear (g1, g2):
// Sigma' = A Sigma A^T with A = [[1 + g1, g2], [g2, 1 - g1]] / sqrt(1 - g^2) acting on (x, y),
// so g1 > 0 stretches along x (columns).
struct Cov2 {
  double xx, yy, xy;
};
inline Cov2 shear_covariance(const Cov2& s, double g1, double g2) {
  const double n = 1.0 / std::sqrt(1.0 - g1 * g1 - g2 * g2);
  const double a = (1 + g1) * n, b = g2 * n, d = (1 - g1) * n;  // A = [[a, b], [b, d]]
  // A S A^T
  const double m00 = a * s.xx + b * s.xy, m01 = a * s.xy + b * s.yy;
  const double m10 = b * s.xx + d * s.xy, m11 = b * s.xy + d * s.yy;
  return {m00 * a + m01 * b, m10 * b + m11 * d, m00 * b + m01 * d};
}

// A noiseless image of one Gaussian galaxy (covariance `gal`, pixels^2, sheared by g) convolved with
// a round Gaussian PSF of width psf_sigma (pixels), sampled at pixel centres.
inline core::ImageD sheared_galaxy_image(int ny, int nx, double yc, double xc, const Cov2& gal, double g1, double g2,
                                         double psf_sigma, double flux) {
  const Cov2 s = shear_covariance(gal, g1, g2);
  core::ImageD image(nx, ny);
  add_gaussian(image, yc, xc, s.xx + psf_sigma * psf_sigma, s.yy + psf_sigma * psf_sigma, s.xy, flux);
  return image;
}

}  // namespace anacal::fpfs::testing
