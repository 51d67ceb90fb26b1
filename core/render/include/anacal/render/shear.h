#pragma once
// 2x2 Jacobians for shapes and lensing (docs/design/simulation.md §3.5). A transform by J maps the profile as
// I'(x) = I(J^-1 x), so F'(k) = |det J| F(J^T k): J = S(g) shears with no flux change, J = sqrt(mu)
// S(g) lenses (det = mu). g is the reduced shear (a - b)/(a + b); g1 > 0 stretches along x.
#include <numbers>

namespace anacal::render {

// [[a, b], [c, d]], acting on column vectors (x, y).
struct Jacobian {
  double a = 1, b = 0, c = 0, d = 1;

  double det() const { return a * d - b * c; }
  Jacobian transposed() const { return {a, c, b, d}; }
  bool is_identity() const { return a == 1 && b == 0 && c == 0 && d == 1; }
};

Jacobian operator*(const Jacobian& l, const Jacobian& r);

struct Shear {
  double g1 = 0, g2 = 0;
};

// S(g) = [[1 + g1, g2], [g2, 1 - g1]] / sqrt(1 - g^2); kInvalidArgument unless |g| < 1.
Jacobian shear_matrix(double g1, double g2);
// sqrt(mu) S(g); kInvalidArgument unless |g| < 1 and mu > 0 (finite).
Jacobian lens_matrix(double g1, double g2, double mu);
// Counter-clockwise rotation by phi (radians) on the x-y plane.
Jacobian rotation_matrix(double phi);

// shear(q, beta): |g| = (1 - q)/(1 + q) at position angle beta (radians, from +x towards +y):
// g1 = |g| cos 2 beta, g2 = |g| sin 2 beta. kInvalidArgument unless 0 < q <= 1.
Shear shear_from_axis_ratio(double q, double beta);
// The inverse: q = (1 - |g|)/(1 + |g|) and beta in (-pi/2, pi/2].
void axis_ratio_from_shear(const Shear& g, double& q, double& beta);

// GalSim's major/minor singular values of J (transform.py _major_minor):
// h1 = hypot(a + d, b - c), h2 = hypot(a - d, b + c), major = (h1 + h2)/2, minor = |h1 - h2|/2.
struct SingularValues {
  double major = 1, minor = 1;
};
SingularValues singular_values(const Jacobian& j);

}  // namespace anacal::render
