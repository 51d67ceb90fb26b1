#pragma once
// Dimensionless NFW projection functions of x = θ/θ_s = R/r_s (docs/design/lensing.md §2.4), evaluated so
// that no branch loses digits: near x = 1 through a series in t = (1 − x)/(1 + x), and for small
// x through a form without the ln(x/2) cancellation of g. Both branches of the closed forms are
// the same function of t: artanh(√t)/√t for t > 0 and arctan(√−t)/√−t for t < 0.
namespace anacal::lensing {

// F(x), with Σ(R) = 2 ρ_s r_s F(x) (Wright & Brainerd 2000). F(1) = 1/3. x > 0.
double nfw_f(double x);

// g(x), with M_2D(<R) = 4π ρ_s r_s^3 g(x) (Bartelmann 1996). g(1) = 1 + ln ½. x >= 0.
double nfw_g(double x);

// max over x of g(x)/x (the peak of the NFW deflection in units of 4 κ_s θ_s).
double nfw_max_g_over_x();

}  // namespace anacal::lensing
