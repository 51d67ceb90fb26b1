#pragma once
// The MCMC chain of a profile fit as a FITS binary table (`anacal-cli fit ... --chain-out`).
#include <string>

#include "anacal/fit/profile_fit.h"

namespace anacal::fit {

// One row per kept step x walker (step-major): step (the sampler's step index, burn-in and
// thinning counted), walker, log10_mass [log10 Msun], concentration (only when free), log_prob;
// EXTNAME CHAIN, header cards WALKERS, STEPS, BURN, THIN, KEPT, SEED, ACCEPT (mean acceptance),
// CMODE. Atomic; kAlreadyExists unless overwrite. kInvalidArgument for a fit without a chain
// (--optimize-only), naming `path`.
void write_chain_fits(const std::string& path, const FitSummary& summary, bool overwrite = false);

}  // namespace anacal::fit
