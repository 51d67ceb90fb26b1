#include "anacal/fit/chain_file.h"

#include <cstdint>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/io/table.h"

namespace anacal::fit {

void write_chain_fits(const std::string& path, const FitSummary& s, bool overwrite) {
  const SamplerResult& c = s.chain;
  if (c.kept_steps <= 0 || c.walkers <= 0 || c.chain.empty())
    core::fail(core::ErrorCode::kInvalidArgument,
               path + ": the fit has no MCMC chain (--optimize-only, or no steps kept after burn-in)");
  const std::size_t rows = static_cast<std::size_t>(c.kept_steps) * static_cast<std::size_t>(c.walkers);
  std::vector<std::int32_t> step(rows), walker(rows);
  std::vector<double> mass(rows), conc(c.dimension > 1 ? rows : 0), log_prob(rows);
  for (int k = 0; k < c.kept_steps; ++k)
    for (int w = 0; w < c.walkers; ++w) {
      const std::size_t i = static_cast<std::size_t>(k) * static_cast<std::size_t>(c.walkers) + static_cast<std::size_t>(w);
      step[i] = s.burn + k * s.thin;
      walker[i] = w;
      mass[i] = c.sample(k, w, 0);
      if (c.dimension > 1) conc[i] = c.sample(k, w, 1);
      log_prob[i] = c.log_prob[i];
    }
  io::Table t;
  t.add("step", std::move(step), "", "sampler step (0-based; burn-in and thinning counted)");
  t.add("walker", std::move(walker), "", "walker index");
  t.add("log10_mass", std::move(mass), "", "log10 of M200c in Msun");
  if (c.dimension > 1) t.add("concentration", std::move(conc), "", "NFW concentration c200c");
  t.add("log_prob", std::move(log_prob), "", "ln posterior (up to a constant)");
  io::Header& h = t.header();
  h.set("WALKERS", c.walkers, "ensemble walkers");
  h.set("STEPS", s.steps, "steps per walker, burn-in included");
  h.set("BURN", s.burn, "leading steps dropped");
  h.set("THIN", s.thin, "every THIN-th step kept after burn-in");
  h.set("KEPT", c.kept_steps, "kept steps per walker (rows = KEPT x WALKERS)");
  h.set("SEED", static_cast<std::int64_t>(s.seed), "sampler seed");
  h.set("ACCEPT", s.mean_acceptance, "mean acceptance fraction");
  h.set("CMODE", s.concentration_model, "concentration: free, fixed:<c> or the c(M) relation");
  io::TableWriteOptions o;
  o.overwrite = overwrite;
  o.extname = "CHAIN";
  io::write_fits_table(path, t, o);
}

}  // namespace anacal::fit
