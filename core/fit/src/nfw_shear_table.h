#pragma once
// F(x) and G(x) = 2 g(x)/x² − F(x) of the NFW profile (κ = 2 κ_s F, γ_t = 2 κ_s G) tabulated on a
// uniform grid in u = ln x and read by 4-point Lagrange interpolation. The fit evaluates g_T at
// fixed θ for ever-changing θ_s, so u = ln θ − ln θ_s costs one subtraction and the table replaces
// ~4 transcendental calls per point (the sampler's hot loop). Both functions are analytic in u;
// with h = 1e-3 the interpolation error is ~1e-14 relative (tested against the closed forms).
// Outside the table the closed forms are used.
#include <vector>

namespace anacal::fit::detail {

class NfwShearTable {
 public:
  static const NfwShearTable& get();
  // F and G at x = exp(u).
  void evaluate(double u, double& f, double& g) const {
    const double s = (u - u0_) * inv_h_;
    const int i = static_cast<int>(s);
    if (s < 1.0 || i >= n_ - 2) return exact(u, f, g);
    const double t = s - i;
    const double tm1 = t - 1.0, tm2 = t - 2.0, tp1 = t + 1.0;
    const double w0 = -t * tm1 * tm2 * (1.0 / 6.0), w1 = 0.5 * tp1 * tm1 * tm2, w2 = -0.5 * tp1 * t * tm2,
                 w3 = tp1 * t * tm1 * (1.0 / 6.0);
    const double* p = values_.data() + 2 * (i - 1);
    f = w0 * p[0] + w1 * p[2] + w2 * p[4] + w3 * p[6];
    g = w0 * p[1] + w1 * p[3] + w2 * p[5] + w3 * p[7];
  }
  static void exact(double u, double& f, double& g);

 private:
  NfwShearTable();
  double u0_, inv_h_;
  int n_;
  std::vector<double> values_;  // (F, G) pairs at u0 + k h
};

}  // namespace anacal::fit::detail
