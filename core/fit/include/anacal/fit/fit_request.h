#pragma once
// A profile fit as its callers state it (`anacal-cli fit profile|catalog`, the server's
// FitService): plain values and option texts. run_profile_fit turns them into the NFW scaling,
// the forward model and ProfileFitOptions, and runs fit_profile; both front ends therefore give
// the same numbers and the same messages. Option texts are the CLI's (`--concentration` etc.).
#include <cstdint>
#include <optional>
#include <string>

#include "anacal/analysis/model.h"
#include "anacal/fit/profile_fit.h"

namespace anacal::fit {

struct ProfileFitRequest {
  ProfileData data;                // bins, g_t, and sigma or a covariance
  std::string profile_label;       // recorded as "profile" in the JSON; names the profile in messages
  std::string covariance_label;    // recorded as "covariance" ("" = none: sigma per bin, JSON null)
  double z_lens = 0, z_source = 0;
  std::string concentration = "free";  // "free", "fixed:C" or "relation"
  std::string relation = "table";      // c(M) for "relation": table, ishiyama21, ishiyama21-physical
  std::string model = "area-average";  // "area-average" or "galaxies"
  std::optional<analysis::ProfileModel> galaxy_model;  // the node model, required for "galaxies"
  std::string galaxy_model_label;      // names it in messages (e.g. PROFILE.csv.model)
  double rmin_mpc = 0, rmin_arcsec = 0;  // scale cut, at most one > 0
  std::string constants = "lenstronomy";
  std::string cosmology = "planck18";
  int walkers = 32, steps = 10000, burn = 5000, thin = 1;
  std::uint64_t seed = 1;
  int threads = 0;  // 0 = all available CPUs
  bool optimize_only = false;
};

// The non-data settings checked on their own, so that callers can refuse a bad request before
// reading files: z_lens, z_source, constants, cosmology, concentration, model, cuts
// (kInvalidArgument naming the option, e.g. "--z-lens must be finite and > 0").
void check_fit_settings(const ProfileFitRequest& request);

// The options fit_profile gets (priors are the defaults of ProfileFitOptions); checks as above.
ProfileFitOptions profile_fit_options(const ProfileFitRequest& request);

// The whole fit: checks, NFW scaling, the area-average or galaxy model (its bins must match the
// profile's, within 1e-9 of theta_hi), fit_profile.
FitSummary run_profile_fit(const ProfileFitRequest& request);

// A covariance estimated from `units` resampling units (jackknife or bootstrap) has a biased
// inverse: E[Ĉ⁻¹] = C⁻¹ (K − 1)/(K − p − 2) for p bins (Hartlap, Simon & Schneider 2007). This
// divides request.data.covariance by that factor, p being the bins left after the request's scale
// cut, and returns the factor. kInvalidArgument (naming `what`) unless units > p + 2.
double apply_hartlap_correction(ProfileFitRequest& request, std::size_t units, const std::string& what);

}  // namespace anacal::fit
