#pragma once
// Where sources go (docs/design/simulation.md §1.2): positions in arcsec relative to the patch centre, in the
// source plane, over a square a little larger than the image so that light from just outside
// falls in.
#include <cstdint>
#include <vector>

namespace anacal::sim {

enum class LayoutKind { kRandom, kRandomDisk, kGrid, kHex };

struct LayoutOptions {
  LayoutKind kind = LayoutKind::kRandom;
  std::int64_t nx = 5000, ny = 5000;  // image size in pixels
  double pixel_scale = 0.2;           // arcsec/pixel
  double extend_ratio = 1.08;         // sampling square side = ceil(max(nx, ny) * extend_ratio) px
  double density_arcmin2 = 238.3;     // random layouts: mean sources per arcmin^2
  double spacing_arcsec = 12.0;       // grid and hex layouts
  bool force_pixel_center = false;    // snap positions so they land on pixel centres
};

struct Offset {
  double dx = 0, dy = 0;  // arcsec from the patch centre ((nx-1)/2, (ny-1)/2) in pixels
};

// Side of the sampling square in pixels.
std::int64_t sampling_side_pixels(const LayoutOptions& options);

// Validates options (kInvalidArgument naming the field) and draws the positions. Random layouts
// draw N ~ Poisson(density * area) first, then all x, then all y.
template <class Rng>
std::vector<Offset> make_layout(const LayoutOptions& options, Rng& rng);

// Poisson variate from uniforms (inversion for small means, PTRS for large ones).
template <class Rng>
std::int64_t poisson(double mean, Rng& rng);

}  // namespace anacal::sim

#include "anacal/sim/layout_impl.h"
