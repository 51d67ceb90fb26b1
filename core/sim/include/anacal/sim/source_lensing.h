#pragma once
// Where each source appears and how it is distorted (docs/design/simulation.md §3): NFW cluster lensing with
// the exact 1-D lens equation, xlens' 50" window behaviour, the shear-only (no-kappa) variant,
// constant shear for calibration tests, or none. Positions are arcsec from the patch centre.
#include <cstdint>
#include <optional>

#include "anacal/lensing/nfw.h"

namespace anacal::sim {

enum class LensMode {
  kNone,
  kNfwExact,        // primary image of the exact lens equation everywhere
  kNfwXlens,        // solve only when the image lands in the 50" x 50" box around the lens
  kConstantShear,   // test value applied as shear gamma, positions mapped by sqrt(mu) S(g)
};

enum class DropReason : std::int32_t {
  kDrawn = 0,
  kNoPrimaryImage = 1,  // the source sits exactly on the lens axis
  kStrongLensing = 2,   // kappa >= 1 or kappa < 0 or det A <= 0 at the image
};

struct SourceLensing {
  double beta_x = 0, beta_y = 0;    // source plane, arcsec from the patch centre
  double theta_x = 0, theta_y = 0;  // image plane, arcsec from the patch centre
  double kappa = 0, gamma1 = 0, gamma2 = 0, g1 = 0, g2 = 0, mu = 1;
  bool solved = false;  // the lens equation moved the source (false where xlens leaves it at beta)
  DropReason drop = DropReason::kDrawn;
};

struct NfwLensingOptions {
  double centre_x = 0, centre_y = 0;  // halo centre, arcsec from the patch centre
  bool no_kappa = false;              // kappa := 0, g = gamma, mu = 1/(1 - |gamma|^2) (xlens' no_kappa)
  bool apply_position_shifts = true;  // false: keep theta = beta, still lens the shape
  double g_max = 0.95;                // |g| beyond this is rescaled, keeping kappa (xlens)
  double xlens_half_window = 25.0;    // arcsec; kNfwXlens only
};

struct ConstantShearOptions {
  int component = 1;         // 1 or 2: which shear component carries the test value
  double value = 0.02;       // |gamma| (not g: g = gamma/(1 - kappa))
  int sign_digit = 1;        // xlens mode digit: 0 -> -value, 1 -> +value, 2 -> 0
  double kappa = 0.0;
};

class SourceLensingModel {
 public:
  static SourceLensingModel none();
  static SourceLensingModel nfw(const lensing::NfwLens& lens, LensMode mode, const NfwLensingOptions& options);
  static SourceLensingModel constant_shear(const ConstantShearOptions& options);  // kInvalidArgument on bad values

  LensMode mode() const { return mode_; }
  // The centre 90-degree twins rotate about (the halo centre, or the patch centre).
  double rotation_centre_x() const { return nfw_.centre_x; }
  double rotation_centre_y() const { return nfw_.centre_y; }

  SourceLensing apply(double beta_x, double beta_y) const;

 private:
  SourceLensing apply_nfw(double beta_x, double beta_y) const;
  LensMode mode_ = LensMode::kNone;
  std::optional<lensing::NfwLens> lens_;
  NfwLensingOptions nfw_;
  ConstantShearOptions shear_;
  double shear_g1_ = 0, shear_g2_ = 0, shear_gamma1_ = 0, shear_gamma2_ = 0, shear_mu_ = 1;
};

// The shear-flipped member of a pair (FieldOptions::shear_sign = -1): gamma -> -gamma and
// g -> -g, keeping the image position, kappa, mu (mu depends on |gamma| only) and the drop reason
// of `s`, which was lensed with +gamma. Zero components stay +0.
void reverse_shear(SourceLensing& s);

// Rotation of a source-plane position by +90 degrees (counter-clockwise) about (cx, cy), as the
// second member of a rotated pair is made (before lensing).
void rotate_quarter_turns(double& x, double& y, double cx, double cy, int quarter_turns);

}  // namespace anacal::sim
