#pragma once
// The C2 smoothstep zeta(x; mu, omega) of the FPFS weights (docs/design/fpfs.md §7.0), as AnaCal evaluates it:
// 0 below mu - omega, 1 above mu + omega (the paper's "0 else" is wrong there), a quintic between.
namespace anacal::fpfs {

inline double smoothstep(double x, double mu, double omega) {
  const double t = (x - mu) / (omega * 2.0) + 0.5;
  if (t < 0) return 0.0;
  if (t <= 1) {
    const double t3 = t * t * t;
    return (6 * t * t - 15 * t + 10) * t3;
  }
  return 1.0;
}

// d zeta / dx.
inline double smoothstep_derivative(double x, double mu, double omega) {
  const double t = (x - mu) / (omega * 2.0) + 0.5;
  if (t < 0 || t > 1) return 0.0;
  const double t2 = t * t;
  return (30 * t2 - 60 * t + 30) * t2 / (omega * 2.0);
}

}  // namespace anacal::fpfs
