// From group sums to m, c per entry and the m = a + b g^2 fits, all with group jackknife errors.
#include <algorithm>
#include <cmath>

#include "anacal/core/error.h"
#include "anacal/fit/bias_fit.h"
#include "anacal/validation/constant_shear.h"

namespace anacal::validation {
namespace {

using core::ErrorCode;

struct FitPoint {
  std::size_t entry;  // index into the summary's entries
  double g;
};

// Fits m(g) of the given entries for the full sample and for each leave-one-group-out sample.
void add_fit(ConstantShearSummary& out, const std::vector<FitPoint>& pts, const std::vector<std::vector<const EntrySums*>>& by_entry,
             bool detect, Population population, std::optional<double> kappa) {
  if (pts.size() < 2) return;
  const std::size_t n_groups = by_entry[pts.front().entry].size();
  std::vector<double> g(pts.size()), m(pts.size()), sigma(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const BiasEstimate& b = detect ? out.entries[pts[i].entry].detect : out.entries[pts[i].entry].forced;
    g[i] = pts[i].g;
    m[i] = b.value.m;
    sigma[i] = b.m_err;
  }
  // Equal weights if any error vanished (a noiseless run whose groups happen to agree).
  if (std::any_of(sigma.begin(), sigma.end(), [](double s) { return !(s > 0) || !std::isfinite(s); }))
    std::fill(sigma.begin(), sigma.end(), 1.0);
  fit::BiasFitSummary full;
  try {
    full = fit::fit_shear_bias(g, m, sigma, "constant-shear m(g)");
  } catch (const core::Error&) {
    return;  // e.g. two entries with the same g_true: no fit
  }
  auto sums_of = [detect](const EntrySums* e) -> const PairSums& { return detect ? e->detect : e->forced; };
  std::vector<PairSums> totals(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (const EntrySums* e : by_entry[pts[i].entry]) totals[i] += sums_of(e);
  std::vector<double> a_loo(n_groups), b_loo(n_groups), m_loo(pts.size());
  for (std::size_t k = 0; k < n_groups; ++k) {
    for (std::size_t i = 0; i < pts.size(); ++i) {
      PairSums loo = totals[i];
      loo -= sums_of(by_entry[pts[i].entry][k]);
      m_loo[i] = bias_from_sums(loo, g[i]).m;
    }
    const fit::BiasFitSummary f = fit::fit_shear_bias(g, m_loo, sigma, "constant-shear m(g)");
    a_loo[k] = f.a;
    b_loo[k] = f.b;
  }
  BiasFit bf;
  bf.population = population;
  bf.detect = detect;
  bf.kappa = kappa;
  bf.points = static_cast<int>(pts.size());
  bf.a = full.a;
  bf.b = full.b;
  bf.a_err = jackknife_error(a_loo);
  bf.b_err = jackknife_error(b_loo);
  bf.a_err_formal = std::sqrt(full.cov_aa);
  bf.b_err_formal = std::sqrt(full.cov_bb);
  bf.chi2 = full.chi2;
  out.fits.push_back(bf);
}

}  // namespace

ConstantShearSummary summarise(const ConstantShearConfig& config, std::span<const GroupResult> groups) {
  validate(config);
  if (groups.size() < 2) core::fail(ErrorCode::kInvalidArgument, "constant shear: the jackknife needs at least 2 groups");
  ConstantShearSummary out;
  out.fingerprint = groups.front().fingerprint;
  out.groups = static_cast<int>(groups.size());
  // Sort by group index so that the result cannot depend on the order groups arrive in (the exact
  // sums already make totals order-free; this fixes the jackknife's floating-point mean too).
  std::vector<const GroupResult*> sorted;
  for (const GroupResult& g : groups) sorted.push_back(&g);
  std::sort(sorted.begin(), sorted.end(), [](const GroupResult* a, const GroupResult* b) { return a->group < b->group; });
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i]->fingerprint != out.fingerprint)
      core::fail(ErrorCode::kInvalidArgument, "constant shear: group " + std::to_string(sorted[i]->group) +
                                                  " was made with another configuration (fingerprint differs)");
    if (i > 0 && sorted[i]->group == sorted[i - 1]->group)
      core::fail(ErrorCode::kInvalidArgument, "constant shear: group " + std::to_string(sorted[i]->group) + " given twice");
  }
  const std::vector<EntryKey> keys = entries_of(config);
  std::vector<std::vector<const EntrySums*>> by_entry(keys.size());
  for (std::size_t e = 0; e < keys.size(); ++e) {
    std::vector<PairSums> forced, detect;
    EntryResult r;
    r.key = keys[e];
    r.g_true = keys[e].g_true();
    for (const GroupResult* g : sorted) {
      const EntrySums* s = g->find(keys[e]);
      if (!s)
        core::fail(ErrorCode::kInvalidArgument, "constant shear: group " + std::to_string(g->group) + " lacks the entry " +
                                                    std::string(to_string(keys[e].population)) + " gamma " +
                                                    std::to_string(keys[e].gamma) + " kappa " + std::to_string(keys[e].kappa));
      by_entry[e].push_back(s);
      forced.push_back(s->forced);
      detect.push_back(s->detect);
      r.galaxies += s->galaxies;
    }
    r.forced = estimate_bias(forced, r.g_true);
    r.detect = estimate_bias(detect, r.g_true);
    out.entries.push_back(r);
  }
  if (config.gammas.size() > 1) {
    for (Population p : config.populations)
      for (bool detect : {false, true}) {
        for (double kappa : config.kappas) {
          std::vector<FitPoint> pts;
          for (std::size_t e = 0; e < keys.size(); ++e)
            if (keys[e].population == p && keys[e].kappa == kappa) pts.push_back({e, keys[e].g_true()});
          add_fit(out, pts, by_entry, detect, p, kappa);
        }
        if (config.kappas.size() > 1) {
          std::vector<FitPoint> pts;
          for (std::size_t e = 0; e < keys.size(); ++e)
            if (keys[e].population == p) pts.push_back({e, keys[e].g_true()});
          add_fit(out, pts, by_entry, detect, p, std::nullopt);
        }
      }
  }
  return out;
}

}  // namespace anacal::validation
