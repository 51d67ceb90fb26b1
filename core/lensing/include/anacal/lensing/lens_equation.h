#pragma once
// The NFW lens equation along the radial direction (docs/design/simulation.md §3.3): the primary (outer,
// same-side) image of a source at source-plane radius β > 0 is the root θ > θ_E of
// β = θ − α(θ). θ − α is negative inside θ_E and α ≤ α_max, so the root lies in [β, β + α_max].
#include <optional>

#include "anacal/lensing/nfw.h"

namespace anacal::lensing {

struct ImagePosition {
  double x = 0, y = 0;  // arcsec from the lens centre
};

// Solved by Newton steps safeguarded by bisection, to the resolution of doubles (residual
// |θ − α(θ) − β| well below 1e-10″). nullopt for β = 0 (the source sits on the lens: no primary
// image); kInvalidArgument for β < 0 or non-finite.
std::optional<double> primary_image_radius(const NfwLens& lens, double beta_arcsec);

// The same for a source at (β_x, β_y): the image lies along β̂ at the solved radius.
std::optional<ImagePosition> primary_image(const NfwLens& lens, double beta_x, double beta_y);

// θ_E with κ̄(<θ_E) = 1 (α(θ_E) = θ_E). NFW's κ̄ diverges at the centre, so it always exists.
double einstein_radius(const NfwLens& lens);

}  // namespace anacal::lensing
