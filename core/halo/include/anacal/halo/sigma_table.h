#pragma once
// σ(R, z) = D(z) σ(R, 0) with the top-hat window, tabulated in R as
// HaloCosmologyParams::sigma_interpolation says: colossus' 19-node not-a-knot spline of log10 σ in
// log10 R (its nodes from colossus' quad over its P(k) spline table) and its inverse spline, or a
// 281-node cubic Hermite table in ln R on exact values and slopes for R in [1e-3, 1e3] with exact
// quadrature outside (kAccurate).
#include <memory>
#include <vector>

#include "anacal/halo/cosmology_params.h"
#include "anacal/halo/growth.h"
#include "anacal/halo/power_spectrum.h"

namespace anacal::halo {

class SigmaTable {
 public:
  // Builds the table (about 0.1 s).
  SigmaTable(const HaloCosmologyParams& params, std::shared_ptr<const LinearPowerSpectrum> power,
             std::shared_ptr<const GrowthFactor> growth);

  // R in comoving Mpc/h within [1e-12, 1e3] (kInvalidArgument outside, as colossus);
  // dln_sigma_dln_r is the derivative of the same interpolant.
  double sigma(double r_mpc_h, double z = 0.0) const;
  double sigma_exact(double r_mpc_h, double z = 0.0) const;  // direct quadrature in ln k
  double dln_sigma_dln_r(double r_mpc_h) const;              // z-independent
  double dln_sigma_dln_r_exact(double r_mpc_h) const;
  // R(σ, z): the inverse, as colossus evaluates it (its inverse spline log10 R(log10 σ) through the
  // same nodes, which is not exactly the forward spline's inverse). kInvalidArgument outside.
  double radius_of_sigma_mpc_h(double sigma, double z = 0.0) const;

 private:
  std::shared_ptr<const LinearPowerSpectrum> power_;
  std::shared_ptr<const GrowthFactor> growth_;
  std::vector<double> ln_sigma_, slope_;  // kAccurate: ln σ(R, 0) and d ln σ / d ln R at the nodes
  double step_ = 0;
  std::vector<double> log_r_, log_sigma_, second_;  // kColossusSpline: log10 R, log10 σ, y''
  std::vector<double> inv_x_, inv_y_, inv_m_;       // kColossusSpline: the inverse spline R(σ)
};

}  // namespace anacal::halo
