#pragma once
// Gauss-Legendre quadrature for the smooth integrals of the renderer's start-up tables.
#include <cmath>
#include <numbers>
#include <vector>

namespace anacal::render::detail {

struct GaussLegendreRule {
  std::vector<double> x, w;  // nodes and weights on [-1, 1]
};

// n-point rule; nodes by Newton's method on the Legendre recurrence (converged to round-off).
inline GaussLegendreRule gauss_legendre(int n) {
  GaussLegendreRule rule;
  rule.x.resize(n);
  rule.w.resize(n);
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double z = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double dp = 0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1, p1 = 0;
      for (int k = 1; k <= n; ++k) {
        const double p2 = p1;
        p1 = p0;
        p0 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p2) / k;
      }
      dp = n * (z * p0 - p1) / (z * z - 1.0);
      const double dz = p0 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    rule.x[i] = -z;
    rule.x[n - 1 - i] = z;
    rule.w[i] = rule.w[n - 1 - i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
  return rule;
}

template <typename F>
double apply_rule(const GaussLegendreRule& rule, const F& f, double a, double b) {
  const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
  double sum = 0;
  for (std::size_t i = 0; i < rule.x.size(); ++i) sum += rule.w[i] * f(mid + half * rule.x[i]);
  return sum * half;
}

}  // namespace anacal::render::detail
