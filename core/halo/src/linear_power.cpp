#include "anacal/halo/linear_power.h"

#include <cmath>

namespace anacal::halo {

HaloCosmology::HaloCosmology(const HaloCosmologyParams& params)
    : params_(params),
      background_(std::make_shared<const Background>(params_)),
      growth_(std::make_shared<const GrowthFactor>(params_, *background_)),
      power_(std::make_shared<const LinearPowerSpectrum>(params_)),
      sigma_(std::make_shared<const SigmaTable>(params_, power_, growth_)) {}

double HaloCosmology::power_linear(double k_h, double z) const {
  const double t = transfer(k_h);
  const double d = growth_factor(z);
  return power_norm() * t * t * std::pow(k_h, params_.n_s) * d * d;
}

double HaloCosmology::peak_height(double m, double z) const {
  return kDeltaCollapse / sigma_of_mass(m, z);
}

}  // namespace anacal::halo
