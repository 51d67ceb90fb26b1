#pragma once
// Template bodies of layout.h (generic over the random generator).
#include <cmath>
#include <numbers>

#include "anacal/core/error.h"

namespace anacal::sim {

void validate_layout(const LayoutOptions& options);
// log(k!) for the PTRS acceptance test.
double log_factorial(std::int64_t k);

template <class Rng>
std::int64_t poisson(double mean, Rng& rng) {
  if (!(mean >= 0) || !std::isfinite(mean)) core::fail(core::ErrorCode::kInvalidArgument, "Poisson mean must be finite and >= 0");
  if (mean == 0) return 0;
  if (mean < 10) {  // inversion by sequential search
    const double u = rng.uniform();
    double p = std::exp(-mean), cdf = p;
    std::int64_t k = 0;
    while (u > cdf && k < 1000) {
      ++k;
      p *= mean / static_cast<double>(k);
      cdf += p;
    }
    return k;
  }
  // Hormann (1993), transformed rejection with squeeze (PTRS).
  const double slam = std::sqrt(mean), loglam = std::log(mean);
  const double b = 0.931 + 2.53 * slam, a = -0.059 + 0.02483 * b;
  const double invalpha = 1.1239 + 1.1328 / (b - 3.4), vr = 0.9277 - 3.6224 / (b - 2);
  for (;;) {
    const double u = rng.uniform() - 0.5, v = rng.uniform();
    const double us = 0.5 - std::fabs(u);
    const auto k = static_cast<std::int64_t>(std::floor((2 * a / us + b) * u + mean + 0.43));
    if (us >= 0.07 && v <= vr) return k;
    if (k < 0 || (us < 0.013 && v > us)) continue;
    if (std::log(v) + std::log(invalpha) - std::log(a / (us * us) + b) <=
        -mean + static_cast<double>(k) * loglam - log_factorial(k))
      return k;
  }
}

template <class Rng>
std::vector<Offset> make_layout(const LayoutOptions& o, Rng& rng) {
  validate_layout(o);
  const double side = static_cast<double>(sampling_side_pixels(o)) * o.pixel_scale;  // arcsec
  const double half = side / 2;
  const double jitter = o.pixel_scale;  // U(-0.5, 0.5) pixel
  std::vector<Offset> out;
  switch (o.kind) {
    case LayoutKind::kRandom:
    case LayoutKind::kRandomDisk: {
      const double area_arcmin2 = (o.kind == LayoutKind::kRandom ? side * side : std::numbers::pi * half * half) / 3600.0;
      const std::int64_t n = poisson(o.density_arcmin2 * area_arcmin2, rng);
      out.resize(static_cast<std::size_t>(n));
      if (o.kind == LayoutKind::kRandom) {
        for (auto& p : out) p.dx = (rng.uniform() - 0.5) * side;
        for (auto& p : out) p.dy = (rng.uniform() - 0.5) * side;
      } else {
        for (auto& p : out) {
          const double r = half * std::sqrt(rng.uniform()), phi = 2 * std::numbers::pi * rng.uniform();
          p.dx = r * std::cos(phi);
          p.dy = r * std::sin(phi);
        }
      }
      break;
    }
    case LayoutKind::kGrid: {
      const auto n_side = static_cast<std::int64_t>(side / o.spacing_arcsec);
      for (std::int64_t j = 0; j < n_side; ++j)
        for (std::int64_t i = 0; i < n_side; ++i) {
          Offset p;
          p.dx = o.spacing_arcsec * (static_cast<double>(i) - (n_side - 1) / 2.0) + (rng.uniform() - 0.5) * jitter;
          p.dy = o.spacing_arcsec * (static_cast<double>(j) - (n_side - 1) / 2.0) + (rng.uniform() - 0.5) * jitter;
          out.push_back(p);
        }
      break;
    }
    case LayoutKind::kHex: {
      const auto n_side = static_cast<double>(static_cast<std::int64_t>(side / o.spacing_arcsec));
      const auto nx = static_cast<std::int64_t>(n_side * std::numbers::sqrt2);
      const auto ny = static_cast<std::int64_t>(n_side * std::numbers::sqrt2 / 0.866);
      const double angle = 2 * std::numbers::pi * rng.uniform();
      const double c = std::cos(angle), s = std::sin(angle);
      for (std::int64_t j = 0; j < ny; ++j)
        for (std::int64_t i = 0; i < nx; ++i) {
          // Lattice point (rows offset by half a spacing), centred on the origin, then rotated.
          const double lx = (static_cast<double>(i) + 0.5 * static_cast<double>(j % 2) - (nx - 1) / 2.0) * o.spacing_arcsec;
          const double ly = (static_cast<double>(j) - (ny - 1) / 2.0) * 0.866 * o.spacing_arcsec;
          Offset p;
          p.dx = c * lx - s * ly + (rng.uniform() - 0.5) * jitter;
          p.dy = s * lx + c * ly + (rng.uniform() - 0.5) * jitter;
          if (std::fabs(p.dx) <= half && std::fabs(p.dy) <= half) out.push_back(p);
        }
      break;
    }
  }
  if (o.force_pixel_center) {
    // Patch centre is at pixel (n-1)/2: snap dx so that centre + dx/scale is an integer.
    const double cx = (static_cast<double>(o.nx) - 1) / 2, cy = (static_cast<double>(o.ny) - 1) / 2;
    for (auto& p : out) {
      p.dx = (std::round(cx + p.dx / o.pixel_scale) - cx) * o.pixel_scale;
      p.dy = (std::round(cy + p.dy / o.pixel_scale) - cy) * o.pixel_scale;
    }
  }
  return out;
}

}  // namespace anacal::sim
