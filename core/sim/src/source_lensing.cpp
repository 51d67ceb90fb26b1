#include "anacal/sim/source_lensing.h"

#include <cmath>
#include <string>

#include "anacal/core/error.h"
#include "anacal/lensing/lens_equation.h"

namespace anacal::sim {
namespace {

using core::ErrorCode;

// Fills g and mu from kappa and gamma, clipping |g| at g_max by rescaling gamma (kappa kept).
void finish(SourceLensing& s, double g_max) {
  double g1 = s.gamma1 / (1 - s.kappa), g2 = s.gamma2 / (1 - s.kappa);
  const double g = std::hypot(g1, g2);
  if (g > g_max) {
    const double f = g_max / g;
    s.gamma1 *= f;
    s.gamma2 *= f;
    g1 *= f;
    g2 *= f;
  }
  s.g1 = g1;
  s.g2 = g2;
  const double det = (1 - s.kappa) * (1 - s.kappa) - (s.gamma1 * s.gamma1 + s.gamma2 * s.gamma2);
  s.mu = 1 / det;
}

}  // namespace

void reverse_shear(SourceLensing& s) {
  for (double* v : {&s.gamma1, &s.gamma2, &s.g1, &s.g2})
    if (*v != 0) *v = -*v;
}

void rotate_quarter_turns(double& x, double& y, double cx, double cy, int quarter_turns) {
  const int q = ((quarter_turns % 4) + 4) % 4;
  double dx = x - cx, dy = y - cy;
  for (int i = 0; i < q; ++i) {
    const double t = dx;
    dx = -dy;
    dy = t;
  }
  x = cx + dx;
  y = cy + dy;
}

SourceLensingModel SourceLensingModel::none() { return {}; }

SourceLensingModel SourceLensingModel::nfw(const lensing::NfwLens& lens, LensMode mode, const NfwLensingOptions& options) {
  if (mode != LensMode::kNfwExact && mode != LensMode::kNfwXlens)
    core::fail(ErrorCode::kInvalidArgument, "NFW lensing needs the exact or the xlens mode");
  if (!(options.g_max > 0 && options.g_max < 1)) core::fail(ErrorCode::kInvalidArgument, "g_max must be in (0, 1)");
  if (!(options.xlens_half_window > 0)) core::fail(ErrorCode::kInvalidArgument, "xlens window must be > 0");
  SourceLensingModel m;
  m.mode_ = mode;
  m.lens_ = lens;
  m.nfw_ = options;
  return m;
}

SourceLensingModel SourceLensingModel::constant_shear(const ConstantShearOptions& o) {
  if (o.component != 1 && o.component != 2)
    core::fail(ErrorCode::kInvalidArgument, "constant shear: component must be 1 or 2, got " + std::to_string(o.component));
  if (o.sign_digit < 0 || o.sign_digit > 2)
    core::fail(ErrorCode::kInvalidArgument, "constant shear: sign digit must be 0 (-g), 1 (+g) or 2 (0)");
  if (!(o.value >= 0 && o.value < 1)) core::fail(ErrorCode::kInvalidArgument, "constant shear: |gamma| must be in [0, 1)");
  if (!(o.kappa >= 0 && o.kappa < 1)) core::fail(ErrorCode::kInvalidArgument, "constant shear: kappa must be in [0, 1)");
  SourceLensingModel m;
  m.mode_ = LensMode::kConstantShear;
  m.shear_ = o;
  const double gamma = o.sign_digit == 0 ? -o.value : o.sign_digit == 1 ? o.value : 0.0;
  (o.component == 1 ? m.shear_gamma1_ : m.shear_gamma2_) = gamma;
  const double det = (1 - o.kappa) * (1 - o.kappa) - gamma * gamma;
  if (!(det > 0)) core::fail(ErrorCode::kInvalidArgument, "constant shear: (1 - kappa)^2 - gamma^2 must be > 0");
  m.shear_g1_ = m.shear_gamma1_ / (1 - o.kappa);
  m.shear_g2_ = m.shear_gamma2_ / (1 - o.kappa);
  m.shear_mu_ = 1 / det;
  return m;
}

SourceLensing SourceLensingModel::apply(double beta_x, double beta_y) const {
  SourceLensing s;
  s.beta_x = s.theta_x = beta_x;
  s.beta_y = s.theta_y = beta_y;
  switch (mode_) {
    case LensMode::kNone:
      return s;
    case LensMode::kConstantShear: {
      s.kappa = shear_.kappa;
      s.gamma1 = shear_gamma1_;
      s.gamma2 = shear_gamma2_;
      s.g1 = shear_g1_;
      s.g2 = shear_g2_;
      s.mu = shear_mu_;
      // theta = sqrt(mu) S(g) beta about the patch centre, S = [[1+g1, g2], [g2, 1-g1]]/sqrt(1-g^2).
      const double f = std::sqrt(s.mu / (1 - (s.g1 * s.g1 + s.g2 * s.g2)));
      s.theta_x = f * ((1 + s.g1) * beta_x + s.g2 * beta_y);
      s.theta_y = f * (s.g2 * beta_x + (1 - s.g1) * beta_y);
      s.solved = true;
      return s;
    }
    case LensMode::kNfwExact:
    case LensMode::kNfwXlens:
      return apply_nfw(beta_x, beta_y);
  }
  return s;
}

SourceLensing SourceLensingModel::apply_nfw(double beta_x, double beta_y) const {
  SourceLensing s;
  s.beta_x = beta_x;
  s.beta_y = beta_y;
  const double bx = beta_x - nfw_.centre_x, by = beta_y - nfw_.centre_y;
  const auto image = lensing::primary_image(*lens_, bx, by);
  if (!image) {
    s.theta_x = beta_x;
    s.theta_y = beta_y;
    s.drop = DropReason::kNoPrimaryImage;
    return s;
  }
  double tx = image->x, ty = image->y;
  s.solved = true;
  if (mode_ == LensMode::kNfwXlens &&
      !(std::fabs(tx) < nfw_.xlens_half_window && std::fabs(ty) < nfw_.xlens_half_window)) {
    // xlens' solver searches only a window around the lens; outside it the source stays put and
    // is lensed where it is.
    tx = bx;
    ty = by;
    s.solved = false;
  }
  const lensing::LensingValues v = lens_->at(tx, ty);
  s.kappa = nfw_.no_kappa ? 0.0 : v.kappa;
  s.gamma1 = v.gamma1;
  s.gamma2 = v.gamma2;
  if (nfw_.apply_position_shifts) {
    s.theta_x = nfw_.centre_x + tx;
    s.theta_y = nfw_.centre_y + ty;
  } else {
    s.theta_x = beta_x;
    s.theta_y = beta_y;
  }
  const double det = (1 - v.kappa) * (1 - v.kappa) - (v.gamma1 * v.gamma1 + v.gamma2 * v.gamma2);
  if (!nfw_.no_kappa && (v.kappa >= 1 || v.kappa < 0 || det <= 0)) {
    s.drop = DropReason::kStrongLensing;
    s.g1 = s.g2 = 0;
    s.mu = 1 / det;
    return s;
  }
  finish(s, nfw_.g_max);
  if (!(s.mu > 0)) s.drop = DropReason::kStrongLensing;
  return s;
}

}  // namespace anacal::sim
