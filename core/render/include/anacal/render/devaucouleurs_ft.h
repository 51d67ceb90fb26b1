#pragma once
// The Fourier transform of the untruncated de Vaucouleurs profile (Sersic n = 4),
// I(r) ∝ exp(-b (r/hlr)^(1/4)), which has no closed form (docs/design/simulation.md §4.1).
//
// The transform of the unit-hlr, unit-flux profile, F(kappa) with kappa = k hlr, is
//   F(kappa) = b^8/Gamma(8) ∫_0^∞ u^7 e^{-b u} J0(kappa u^4) du            (u = r^(1/4)).
// J0 = Re H0^(1), and rotating the contour to u = s e^{i pi/8} turns the Hankel function into
// K0(kappa s^4), which decays instead of oscillating:
//   F(kappa) = 2 b^8/(pi Gamma(8)) ∫_0^∞ s^7 e^{-a s} sin(c s) K0(kappa s^4) ds,
//   a = b cos(pi/8), c = b sin(pi/8).
// That integral is smooth and short (s < 9): a fixed 264-node Gauss-Legendre rule reaches ~1e-11
// at every kappa. It is tabulated once per process (thread-safe lazy start-up, ~0.15 s) as
// F on a log-kappa grid (step 0.02, padded by 20 nodes at each end) with a natural cubic
// spline for kappa in [1e-3, 1.2e4]: error < 1e-8 relative, ~kappa^2 1e-9 absolute at small kappa. Below the grid a series is exact to
// 1e-12; above it the leading power law kappa^(-9/4) of the r^(1/4) cusp continues the table
// (F < 1e-6 there, far beyond any PSF's maxk).
namespace anacal::render::devaucouleurs {

// b with P(8, b) = 1/2 (the regularised lower incomplete gamma): the half-light radius is
// b^4 scale radii. b = 7.66924944...
double b();

// Q(8, z) = Gamma(8, z)/Gamma(8) = e^{-z} sum_{k<8} z^k/k!, the flux fraction beyond
// r = (z/b)^4 hlr.
double upper_gamma8(double z);

// Radius (in hlr) outside which the fraction `missing` of the flux lies: Q(8, b r^(1/4)) = missing.
double missing_flux_radius(double missing);

// F(kappa) from the table (the spline; series below, power law above).
double ft(double kappa);

// The same at q = kappa^2 by the fast table (cubic Hermite pieces, 128 per octave of q, indexed by
// q's bits, no logarithm; within 1e-9 of ft()). What drawing uses.
double ft_ksq(double kappa_sq);
// Bulk: out[i] += scale * F at kappa^2 = q[i].
void add_ft_ksq(const double* q, int n, double scale, double* out);

// F(kappa) by the contour integral, to ~1e-11 (slow: ~0.15 ms). Used to build the table.
double ft_direct(double kappa);

// The table's range and step in ln kappa (for tests).
struct TableInfo {
  double kappa_min, kappa_max, dln_kappa;
  int size;
};
TableInfo table_info();

}  // namespace anacal::render::devaucouleurs
