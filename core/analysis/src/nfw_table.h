#pragma once
// Cubic-spline tables of the NFW functions for the fast forward model: on u = ln x (x = θ/θ_s),
// F̃(u) = F(x)(1 + x)² and Ã(u) = A(x)(1 + x)² with A = 2g(x)/x² − F (so γ_t = 2κ_s A), both
// smooth and O(1)–O(u) over the whole range, so that
//   g_T = 2κ_s Ã / ((1 + x)² − 2κ_s F̃)
// costs two cubics and one division. Outside the table the exact functions are used.
#include <vector>

namespace anacal::analysis::detail {

class NfwSplineTable {
 public:
  static const NfwSplineTable& get();  // built once, thread-safe

  static constexpr double kUMin = -16.0, kUMax = 16.0;
  static constexpr int kPerUnit = 64;  // intervals per unit of ln x
  static constexpr int kGuard = 64;    // intervals at each end left to the exact functions

  // F̃ and Ã at u = ln x, x = e^u (both given to save an exp); exact outside the table.
  inline void eval(double u, double x, double& f_tilde, double& a_tilde) const {
    // The natural end conditions are wrong by O(h²) at the ends; the error decays by 0.27 per
    // node, so the outer kGuard intervals are not used.
    const double p = (u - kUMin) * kPerUnit;
    if (!(p >= kGuard) || !(p < static_cast<double>(intervals_ - kGuard))) return exact(x, f_tilde, a_tilde);
    const int i = static_cast<int>(p);
    const double t = p - i;
    const double* c = &coef_[static_cast<std::size_t>(i) * 8];
    f_tilde = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
    a_tilde = c[4] + t * (c[5] + t * (c[6] + t * c[7]));
  }
  static void exact(double x, double& f_tilde, double& a_tilde);

 private:
  NfwSplineTable();
  int intervals_ = 0;
  std::vector<double> coef_;  // per interval: F̃ cubic (4), Ã cubic (4) in t ∈ [0, 1)
};

}  // namespace anacal::analysis::detail
