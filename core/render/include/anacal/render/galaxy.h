#pragma once
// One catalogue galaxy (docs/design/simulation.md §2.2, §3.5): an exponential disk, a de Vaucouleurs bulge
// and a point source (AGN, Gaussian sigma = 1e-4"), each with its own intrinsic shape, summed and
// then lensed by J = sqrt(mu) S(g). The order is GalSim's: component shapes, sum, lens; the PSF
// and the pixel come at drawing time.
#include <string>
#include <string_view>

#include "anacal/render/profiles.h"

namespace anacal::render {

inline constexpr double kPointSourceSigma = 1e-4;  // arcsec (xlens' AGN)

struct GalaxySpec {
  double x = 0, y = 0;  // 0-based pixel position of the lensed centroid
  double flux_disk = 0, hlr_disk = 0, e1_disk = 0, e2_disk = 0;
  double flux_bulge = 0, hlr_bulge = 0, e1_bulge = 0, e2_bulge = 0;
  double flux_point = 0;  // intrinsic fluxes; the lensed flux is mu times their sum
  double g1 = 0, g2 = 0, mu = 1;

  double intrinsic_flux() const { return flux_disk + flux_bulge + flux_point; }
};

// kInvalidArgument naming `where` (e.g. "gals.csv line 7") and the field for: non-finite values,
// negative fluxes or radii, a component with flux > 0 and hlr = 0, |e| >= 1, |g| >= 1, mu <= 0.
void validate(const GalaxySpec& galaxy, std::string_view where);

// The lensed galaxy centred on the origin (the renderer places it at x, y), or nullptr if every
// flux is 0. Components with zero flux are left out. A single component is lensed directly, so
// the two transforms collapse into one (GalSim's comp.shear(e).lens(g, mu)); several are summed
// first (GalSim's Add(...).lens(g, mu)).
KProfilePtr make_galaxy(const GalaxySpec& galaxy, const GSParams& gsparams = {});

}  // namespace anacal::render
