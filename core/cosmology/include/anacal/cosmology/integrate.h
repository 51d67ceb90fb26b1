#pragma once
// Quadrature for smooth integrands: Gauss–Legendre rules and an adaptive composite rule. Distances
// need 1e-10 relative; 1/E(z) is analytic near the real axis, so a 20-point panel already gives
// ~1e-16 and the bisection only guards against rough integrands.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace anacal::cosmology {

struct GaussLegendreRule {
  std::vector<double> nodes;    // on [-1, 1], ascending
  std::vector<double> weights;  // sum 2
};

// The n-point rule (1 <= n <= 200; kInvalidArgument otherwise), computed once per n.
const GaussLegendreRule& gauss_legendre(int n);

// ∫_a^b f(x) dx with the rule mapped to [a, b].
template <class F>
double integrate_gauss_legendre(F&& f, double a, double b, const GaussLegendreRule& rule) {
  const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
  double sum = 0.0;
  for (std::size_t i = 0; i < rule.nodes.size(); ++i) sum += rule.weights[i] * f(mid + half * rule.nodes[i]);
  return half * sum;
}

// ∫_a^b f by globally adaptive bisection: each panel's error is |G(halves) − G(panel)| with the
// 20-point rule G; the panel with the largest error is split until the summed error is below
// rel_tol of the integral (or max_panels is reached, for integrands that never get there).
template <class F>
double integrate(F&& f, double a, double b, double rel_tol = 1e-14, int max_panels = 2000) {
  if (a == b) return 0.0;
  const GaussLegendreRule& rule = gauss_legendre(20);
  struct Panel {
    double a, b, value, error;
  };
  auto make = [&](double lo, double hi) {
    const double mid = 0.5 * (lo + hi);
    const double whole = integrate_gauss_legendre(f, lo, hi, rule);
    const double halves = integrate_gauss_legendre(f, lo, mid, rule) + integrate_gauss_legendre(f, mid, hi, rule);
    return Panel{lo, hi, halves, std::abs(halves - whole)};
  };
  auto by_error = [](const Panel& p, const Panel& q) { return p.error < q.error; };
  std::vector<Panel> heap{make(a, b)};
  double total = heap.front().value, error = heap.front().error;
  while (error > rel_tol * std::abs(total) && static_cast<int>(heap.size()) < max_panels) {
    std::pop_heap(heap.begin(), heap.end(), by_error);
    const Panel worst = heap.back();
    heap.pop_back();
    const double mid = 0.5 * (worst.a + worst.b);
    for (const Panel& p : {make(worst.a, mid), make(mid, worst.b)}) {
      heap.push_back(p);
      std::push_heap(heap.begin(), heap.end(), by_error);
    }
    // Re-sum rather than update, so rounding does not accumulate over many splits.
    total = error = 0.0;
    for (const Panel& p : heap) total += p.value, error += p.error;
  }
  return total;
}

}  // namespace anacal::cosmology
