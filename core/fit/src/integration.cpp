#include "anacal/fit/integration.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "anacal/core/error.h"

namespace anacal::fit {

void AnalysisProfileModel::predict(double log10_mass, double concentration, std::span<double> out) const {
  const lensing::NfwLens lens = scaling_.lens(std::pow(10.0, log10_mass), concentration);
  model_.predict(lens.theta_s(), lens.kappa_s(), out);
}

ConcentrationRelation halo_concentration_relation(halo::ConcentrationRelation which, double z_lens,
                                                  double log10_m_min, double log10_m_max) {
  const std::string name(halo::to_string(which));
  if (which == halo::ConcentrationRelation::kTable) {
    halo::concentration_relation(1e15, z_lens, which);  // fails now (not in the sampler) for z != 0.25
    return {name, [z_lens](double m) { return halo::concentration_relation(m, z_lens, halo::ConcentrationRelation::kTable); }};
  }
  if (!(log10_m_min < log10_m_max)) core::fail(core::ErrorCode::kInvalidArgument, "c(M) table: need min < max");
  constexpr int kPoints = 301;
  auto table = std::make_shared<std::vector<double>>(kPoints);
  const double step = (log10_m_max - log10_m_min) / (kPoints - 1);
  for (int i = 0; i < kPoints; ++i)
    (*table)[i] = halo::concentration_relation(std::pow(10.0, log10_m_min + i * step), z_lens, which);
  return {name, [table, log10_m_min, step](double m) {
            // 4-point Lagrange in log10 M; clamped to the tabulated range (the prior's).
            const double s = std::clamp((std::log10(m) - log10_m_min) / step, 0.0, static_cast<double>(kPoints - 1));
            const int i = std::clamp(static_cast<int>(s), 1, kPoints - 3);
            const double t = s - i, tm1 = t - 1, tm2 = t - 2, tp1 = t + 1;
            const double* p = table->data() + i - 1;
            return -t * tm1 * tm2 / 6 * p[0] + tp1 * tm1 * tm2 / 2 * p[1] - tp1 * t * tm2 / 2 * p[2] +
                   tp1 * t * tm1 / 6 * p[3];
          }};
}

}  // namespace anacal::fit
