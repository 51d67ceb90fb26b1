#pragma once
// colossus' σ(R) integral reproduced step by step, including its numerical error: colossus
// integrates with scipy's quad (QUADPACK dqagse, 21-point Gauss–Kronrod) at epsrel 3e-3 between
// limits found on a Δ ln k = 2 grid, which leaves errors of ~1e-5 in its σ nodes; the mass function
// amplifies those ~30-fold at 3e15 Msun/h. Reproducing them brings σ to 1e-8 of colossus.
#include <functional>

namespace anacal::halo::detail {

// ∫_a^b f by QUADPACK's globally adaptive GK21 bisection (dqagse's rule and error estimate, bisect
// the largest-error interval until the summed estimate is below epsrel |I|, at most `limit`
// intervals). The ε-extrapolation of dqagse is not reproduced; it does not engage here.
double quadpack_gk21(const std::function<double(double)>& f, double a, double b, double epsrel, int limit);

// colossus Cosmology._sigmaExact(R, filt = 'tophat') for a power spectrum p(k) (k in h/Mpc):
// the integrand P W² k³ in ln k, limits where it falls below 1e-6 of its maximum on the test grid
// ln k = ln 1e-7 + 2i, quad at epsrel 3e-3 with 100 intervals, σ = sqrt(I / 2π²).
double colossus_sigma(double r_mpc_h, const std::function<double(double)>& p);

}  // namespace anacal::halo::detail
