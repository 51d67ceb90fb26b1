#pragma once
// The fit's bridges to the neighbouring modules: core/analysis's per-bin forward model and
// core/halo's c(M) relations.
#include <string_view>

#include "anacal/analysis/model.h"
#include "anacal/fit/nfw_model.h"
#include "anacal/halo/concentration_relation.h"

namespace anacal::fit {

// analysis::ProfileModel (response-weighted galaxy nodes or area average) as a BinnedModel. Bins
// whose inner edge has κ >= 1 come back NaN from ProfileModel, so the fit gives them ln p = -inf.
class AnalysisProfileModel final : public BinnedModel {
 public:
  AnalysisProfileModel(NfwScaling scaling, analysis::ProfileModel model)
      : scaling_(scaling), model_(std::move(model)) {}
  std::size_t bins() const override { return model_.num_bins(); }
  void predict(double log10_mass, double concentration, std::span<double> out) const override;
  const analysis::ProfileModel& model() const { return model_; }

 private:
  NfwScaling scaling_;
  analysis::ProfileModel model_;
};

// halo::concentration_relation at z_lens as the fit's c(M). The ishiyama21 variants are tabulated
// once on 301 points in log10 M over [log10_m_min, log10_m_max] and read by cubic interpolation
// (the sampler calls c(M) ~3e5 times; the table agrees with direct calls to ~1e-6, tested); the
// Table relation (z = 0.25 only; flat outside 1e14..1.1e15 Msun) is called directly. Names:
// "table", "ishiyama21" (Msun read as Msun/h, the Table's reading), "ishiyama21-physical".
ConcentrationRelation halo_concentration_relation(halo::ConcentrationRelation which, double z_lens,
                                                  double log10_m_min = 13.0, double log10_m_max = 16.0);

}  // namespace anacal::fit
