#include "anacal/fit/fit_report.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "anacal/core/number_text.h"
#include "anacal/core/version.h"
#include "anacal/cosmology/constants.h"

namespace anacal::fit {
namespace {

nlohmann::ordered_json parameter_json(const ParameterSummary& p) {
  nlohmann::ordered_json j;
  j["median"] = p.median;
  j["p16"] = p.p16;
  j["p84"] = p.p84;
  j["best_fit"] = p.best_fit;
  j["mean"] = p.mean;
  j["std"] = p.stddev;
  j["free"] = p.free;
  return j;
}

}  // namespace

std::string fit_summary_json(const FitSummary& s, const ProfileFitRequest& r, const ReportNotes& notes) {
  const ProfileFitOptions fo;  // the priors run_profile_fit uses
  nlohmann::ordered_json j;
  j["log10_mass"] = parameter_json(s.log10_mass);
  j["concentration"] = parameter_json(s.concentration);
  j["best_fit"] = {{"log10_mass", s.log10_mass.best_fit},
                   {"m200c_msun", std::pow(10.0, s.log10_mass.best_fit)},
                   {"concentration", s.concentration.best_fit}};
  j["correlation"] = s.correlation;
  j["chi2"] = s.chi2;
  j["dof"] = s.dof;
  j["chi2_per_dof"] = s.chi2_per_dof;
  j["acceptance"] = s.mean_acceptance;
  j["acceptance_per_walker"] = s.acceptance;
  j["autocorr_time"] = s.autocorr_time;
  j["effective_samples"] = s.effective_samples;
  j["converged"] = s.converged;
  j["usable"] = s.usable;
  j["message"] = s.message;
  j["samples"] = s.samples;
  j["walkers"] = s.walkers;
  j["steps"] = s.steps;
  j["burn"] = s.burn;
  j["thin"] = s.thin;
  j["seed"] = s.seed;
  j["threads"] = s.threads;
  j["concentration_model"] = s.concentration_model;
  j["model"] = r.model;
  j["bins_used"] = s.bins_used;
  j["scale_cut_arcsec"] = s.scale_cut_arcsec;
  j["priors"] = {{"log10_mass", {fo.log10_mass_min, fo.log10_mass_max}},
                 {"concentration", {fo.concentration_min, fo.concentration_max}}};
  j["z_lens"] = r.z_lens;
  j["z_source"] = r.z_source;
  j["cosmology"] = r.cosmology;
  j["constants"] = cosmology::to_string(cosmology::parse_constant_set(r.constants, "--constants"));
  j["profile"] = r.profile_label;
  j["covariance"] =
      r.covariance_label.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.covariance_label);
  for (const auto& [key, value] : notes) j[key] = value;
  j["seconds"] = {{"optimizer", s.optimizer_seconds}, {"sampler", s.sampler_seconds}, {"total", s.total_seconds}};
  j["version"] = core::product_version();
  return j.dump(2) + '\n';
}

std::string fit_summary_text(const FitSummary& s, const ReportNotes& notes) {
  std::string out = s.brief_report();
  for (const auto& [key, value] : notes) out += "  " + key + ": " + value + "\n";
  return out;
}

std::string bias_fit_json(const BiasFitSummary& r, bool relative_sigma, const std::string& table_label) {
  const double caa = relative_sigma ? r.scaled_cov_aa : r.cov_aa, cab = relative_sigma ? r.scaled_cov_ab : r.cov_ab,
               cbb = relative_sigma ? r.scaled_cov_bb : r.cov_bb;
  nlohmann::ordered_json j;
  j["a"] = r.a;
  j["b"] = r.b;
  j["sigma_a"] = std::sqrt(caa);
  j["sigma_b"] = std::sqrt(cbb);
  j["covariance"] = {{caa, cab}, {cab, cbb}};
  j["absolute_sigma"] = !relative_sigma;
  j["chi2"] = r.chi2;
  j["dof"] = r.dof;
  j["points"] = r.points;
  j["usable"] = r.usable;
  j["message"] = r.message;
  j["table"] = table_label;
  return j.dump(2) + '\n';
}

std::string bias_fit_text(const BiasFitSummary& r, bool relative_sigma) {
  const double caa = relative_sigma ? r.scaled_cov_aa : r.cov_aa, cab = relative_sigma ? r.scaled_cov_ab : r.cov_ab,
               cbb = relative_sigma ? r.scaled_cov_bb : r.cov_bb;
  std::ostringstream out;
  out << "a " << core::format_significant(r.a, 17) << " +- " << core::format_significant(std::sqrt(caa), 17) << "\n"
      << "b " << core::format_significant(r.b, 17) << " +- " << core::format_significant(std::sqrt(cbb), 17) << "\n"
      << "cov(a,a) " << core::format_significant(caa, 17) << "\ncov(a,b) " << core::format_significant(cab, 17) << "\ncov(b,b) " << core::format_significant(cbb, 17) << "\n"
      << "chi2 " << core::format_significant(r.chi2, 17) << " dof " << r.dof << "\n"
      << "covariance " << (relative_sigma ? "scaled by chi2/dof (relative sigma)" : "absolute sigma") << "\n";
  return out.str();
}

}  // namespace anacal::fit
