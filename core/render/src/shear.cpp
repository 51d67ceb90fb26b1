#include "anacal/render/shear.h"

#include <cmath>
#include <sstream>

#include "anacal/core/error.h"

namespace anacal::render {
namespace {

void check_shear(double g1, double g2, const char* who) {
  const double g = std::hypot(g1, g2);
  if (!std::isfinite(g1) || !std::isfinite(g2) || !(g < 1.0)) {
    std::ostringstream msg;
    msg << who << ": |g| must be < 1, got (" << g1 << ", " << g2 << ")";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
}

}  // namespace

Jacobian operator*(const Jacobian& l, const Jacobian& r) {
  return {l.a * r.a + l.b * r.c, l.a * r.b + l.b * r.d, l.c * r.a + l.d * r.c, l.c * r.b + l.d * r.d};
}

Jacobian shear_matrix(double g1, double g2) {
  check_shear(g1, g2, "shear");
  const double f = 1.0 / std::sqrt(1.0 - (g1 * g1 + g2 * g2));
  return {(1.0 + g1) * f, g2 * f, g2 * f, (1.0 - g1) * f};
}

Jacobian lens_matrix(double g1, double g2, double mu) {
  check_shear(g1, g2, "lens");
  if (!std::isfinite(mu) || !(mu > 0)) {
    std::ostringstream msg;
    msg << "lens: mu must be finite and > 0, got " << mu;
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  const Jacobian s = shear_matrix(g1, g2);
  const double m = std::sqrt(mu);
  return {m * s.a, m * s.b, m * s.c, m * s.d};
}

Jacobian rotation_matrix(double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {c, -s, s, c};
}

Shear shear_from_axis_ratio(double q, double beta) {
  if (!std::isfinite(q) || !(q > 0 && q <= 1) || !std::isfinite(beta)) {
    std::ostringstream msg;
    msg << "shear_from_axis_ratio: need 0 < q <= 1 and a finite angle, got q = " << q << ", beta = " << beta;
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  const double g = (1.0 - q) / (1.0 + q);
  return {g * std::cos(2.0 * beta), g * std::sin(2.0 * beta)};
}

void axis_ratio_from_shear(const Shear& g, double& q, double& beta) {
  check_shear(g.g1, g.g2, "axis_ratio_from_shear");
  const double m = std::hypot(g.g1, g.g2);
  q = (1.0 - m) / (1.0 + m);
  beta = m > 0 ? 0.5 * std::atan2(g.g2, g.g1) : 0.0;
}

SingularValues singular_values(const Jacobian& j) {
  const double h1 = std::hypot(j.a + j.d, j.b - j.c);
  const double h2 = std::hypot(j.a - j.d, j.b + j.c);
  return {0.5 * std::abs(h1 + h2), 0.5 * std::abs(h1 - h2)};
}

}  // namespace anacal::render
