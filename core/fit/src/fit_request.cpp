#include "anacal/fit/fit_request.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/cosmology/constants.h"
#include "anacal/cosmology/cosmology.h"
#include "anacal/fit/integration.h"
#include "anacal/halo/concentration_relation.h"

namespace anacal::fit {
namespace {

[[noreturn]] void bad(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

// "free", "fixed:C" or "relation".
void parse_concentration(const std::string& text, ProfileFitOptions& o) {
  if (text == "free") {
    o.mode = ConcentrationMode::kFree;
  } else if (text == "relation") {
    o.mode = ConcentrationMode::kRelation;
  } else if (text.rfind("fixed:", 0) == 0) {
    o.mode = ConcentrationMode::kFixed;
    const std::string value = text.substr(6);
    std::size_t used = 0;
    double c = 0;
    try {
      c = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != value.size() || value.empty() || !std::isfinite(c) || c <= 0)
      bad("--concentration fixed:C needs a finite C > 0 (got '" + text + "')");
    o.fixed_concentration = c;
  } else {
    bad("--concentration must be free, fixed:C or relation (got '" + text + "')");
  }
}

// The galaxy node model, checked against the profile's bins.
std::unique_ptr<BinnedModel> galaxy_model(const ProfileFitRequest& r, const NfwScaling& scaling) {
  if (!r.galaxy_model) bad("--model galaxies needs the forward-model nodes of the profile");
  const analysis::ProfileModel& model = *r.galaxy_model;
  const std::string& path = r.galaxy_model_label;
  if (model.num_bins() != r.data.g_t.size())
    bad(path + ": the model file has " + std::to_string(model.num_bins()) + " bins, " + r.profile_label + " has " +
        std::to_string(r.data.g_t.size()));
  for (std::size_t b = 0; b < model.num_bins(); ++b) {
    const double tol = 1e-9 * r.data.theta_hi[b];
    if (std::abs(model.theta_lo(b) - r.data.theta_lo[b]) > tol || std::abs(model.theta_hi(b) - r.data.theta_hi[b]) > tol)
      bad(path + ": bin " + std::to_string(b) + " edges differ from " + r.profile_label);
  }
  return std::make_unique<AnalysisProfileModel>(scaling, model);
}

}  // namespace

void check_fit_settings(const ProfileFitRequest& r) {
  if (!std::isfinite(r.z_lens) || r.z_lens <= 0) bad("--z-lens must be finite and > 0 (got " + core::format_significant(r.z_lens, 17) + ")");
  if (!std::isfinite(r.z_source) || r.z_source <= r.z_lens)
    bad("--z-source must be finite and > --z-lens (got " + core::format_significant(r.z_source, 17) + ")");
  cosmology::parse_constant_set(r.constants, "--constants");
  cosmology::Cosmology::named(r.cosmology);
  ProfileFitOptions probe;
  parse_concentration(r.concentration, probe);
  if (probe.mode == ConcentrationMode::kRelation) halo::parse_concentration_relation(r.relation);
  if (r.model != "area-average" && r.model != "galaxies")
    bad("--model must be area-average or galaxies (got '" + r.model + "')");
  if (r.rmin_mpc > 0 && r.rmin_arcsec > 0) bad("--rmin-mpc and --rmin-arcsec exclude each other");
}

ProfileFitOptions profile_fit_options(const ProfileFitRequest& r) {
  check_fit_settings(r);
  const auto constants = cosmology::parse_constant_set(r.constants, "--constants");
  const NfwScaling scaling(r.z_lens, r.z_source, cosmology::Cosmology::named(r.cosmology), constants);
  ProfileFitOptions fo;
  parse_concentration(r.concentration, fo);
  if (fo.mode == ConcentrationMode::kRelation)
    fo.relation = halo_concentration_relation(halo::parse_concentration_relation(r.relation), r.z_lens,
                                              fo.log10_mass_min, fo.log10_mass_max);
  fo.rmin_arcsec = r.rmin_arcsec;
  fo.rmin_mpc = r.rmin_mpc;
  fo.arcsec_per_mpc = scaling.arcsec_per_mpc();
  fo.sampler.walkers = r.walkers;
  fo.sampler.steps = r.steps;
  fo.sampler.burn = r.burn;
  fo.sampler.thin = r.thin;
  fo.sampler.seed = r.seed;
  fo.sampler.threads = r.threads;
  fo.run_sampler = !r.optimize_only;
  return fo;
}

FitSummary run_profile_fit(const ProfileFitRequest& r) {
  const ProfileFitOptions fo = profile_fit_options(r);
  const NfwScaling scaling(r.z_lens, r.z_source, cosmology::Cosmology::named(r.cosmology),
                           cosmology::parse_constant_set(r.constants, "--constants"));
  std::unique_ptr<BinnedModel> model;
  if (r.model == "galaxies") model = galaxy_model(r, scaling);
  else model = std::make_unique<AreaAverageNfwModel>(scaling, r.data.theta_lo, r.data.theta_hi);
  return fit_profile(r.data, *model, fo);
}

double apply_hartlap_correction(ProfileFitRequest& r, std::size_t units, const std::string& what) {
  const std::size_t used = bins_after_scale_cut(r.data, scale_cut_arcsec(profile_fit_options(r))).size();
  if (units <= used + 2)
    bad(what + " over " + std::to_string(units) + " units cannot be inverted for the " + std::to_string(used) +
        " bins fitted (the Hartlap correction needs more than bins + 2 units)");
  if (r.data.covariance.size() != r.data.g_t.size() * r.data.g_t.size())
    bad(what + ": the covariance is not " + std::to_string(r.data.g_t.size()) + " x " +
        std::to_string(r.data.g_t.size()));
  const double factor = static_cast<double>(units - used - 2) / static_cast<double>(units - 1);
  for (double& c : r.data.covariance) c /= factor;
  return factor;
}

}  // namespace anacal::fit
