#include "nfw_shear_table.h"

#include <cmath>

#include "anacal/lensing/nfw_functions.h"

namespace anacal::fit::detail {
namespace {
constexpr double kLnXMin = -9.2103403719761836;  // ln 1e-4
constexpr double kLnXMax = 11.512925464970229;   // ln 1e5
constexpr double kStep = 1e-3;
}  // namespace

void NfwShearTable::exact(double u, double& f, double& g) {
  const double x = std::exp(u);
  f = lensing::nfw_f(x);
  g = 2.0 * lensing::nfw_g(x) / (x * x) - f;
}

NfwShearTable::NfwShearTable()
    : u0_(kLnXMin), inv_h_(1.0 / kStep), n_(static_cast<int>((kLnXMax - kLnXMin) / kStep) + 1) {
  values_.resize(2 * static_cast<std::size_t>(n_));
  for (int k = 0; k < n_; ++k) exact(u0_ + k * kStep, values_[2 * k], values_[2 * k + 1]);
}

const NfwShearTable& NfwShearTable::get() {
  static const NfwShearTable table;
  return table;
}

}  // namespace anacal::fit::detail
