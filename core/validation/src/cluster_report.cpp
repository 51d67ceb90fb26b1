// The summary as JSON (every number; NaN becomes null) and as a short text report.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "anacal/config/config_builder.h"
#include "anacal/validation/cluster_validation.h"

namespace anacal::validation {
namespace {

using nlohmann::json;

json trend_json(const ResponseTrend& t, const char* variable) {
  json bins = json::array();
  for (const ResponseBin& b : t.bins)
    bins.push_back({{std::string(variable) + "_lo", b.lo},
                    {std::string(variable) + "_hi", b.hi},
                    {"n", b.n},
                    {"mean_r", b.mean_r},
                    {"mean_r_err", b.mean_r_err},
                    {"ratio", b.ratio_to_last},
                    {"ratio_err", b.ratio_to_last_err}});
  return {{"bins", bins},           {"slope", t.slope}, {"slope_err", t.slope_err},
          {"intercept", t.intercept}, {"chi2", t.chi2},   {"dof", t.dof}};
}

json fit_json(const MassFit& f) {
  return {{"response", f.response},
          {"concentration", f.concentration},
          {"rmin_mpc", f.rmin_mpc},
          {"bins_used", f.bins_used},
          {"first_bin_lo_arcsec", f.first_bin_lo_arcsec},
          {"sources_used", f.sources_used},
          {"stack",
           {{"usable", f.stack_usable},
            {"message", f.stack_message},
            {"log10_mass", f.stack_log10_mass},
            {"mass_bias", f.stack_mass_bias},
            {"mass_bias_p16", f.stack_mass_bias_lo},
            {"mass_bias_p84", f.stack_mass_bias_hi},
            {"mass_bias_err", f.stack_mass_bias_err},
            {"mass_bias_bootstrap_err", f.stack_mass_bias_boot_err},
            {"concentration", f.stack_concentration},
            {"chi2", f.stack_chi2},
            {"dof", f.stack_dof}}},
          {"realisations",
           {{"fitted", f.realisations_fitted},
            {"mean_mass_bias", f.mean_mass_bias},
            {"mean_mass_bias_err", f.mean_mass_bias_err},
            {"mass_bias_scatter", f.mass_bias_scatter},
            {"mean_concentration", f.mean_concentration},
            {"concentration_scatter", f.concentration_scatter},
            {"mass_bias", f.realisation_mass_bias}}}};
}

std::string num(double x, int precision = 4) {
  if (!std::isfinite(x)) return "nan";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", precision, x);
  return buf;
}

}  // namespace

std::string cluster_summary_json(const ClusterValidationSummary& s, const ClusterValidationConfig& c,
                                 const ClusterRunReport* run) {
  json haloes = json::array();
  for (const ClusterHaloSummary& h : s.haloes) {
    json profile = json::array();
    for (const ClusterProfileBin& b : h.profile)
      profile.push_back({{"theta_lo", b.theta_lo}, {"theta_hi", b.theta_hi}, {"theta_mean", b.theta_mean},
                         {"n_sources", b.n_sources}, {"g_t", b.g_t}, {"g_t_err", b.g_t_err}, {"g_x", b.g_x},
                         {"g_x_err", b.g_x_err}, {"g_t_global", b.g_t_global}, {"g_t_smooth", b.g_t_smooth},
                         {"g_t_even", b.g_t_even}, {"g_t_even_err", b.g_t_even_err}, {"g_true", b.g_true},
                         {"m", b.m}, {"m_err", b.m_err}, {"m_global", b.m_global}, {"m_smooth", b.m_smooth},
                         {"r_t", b.r_t}});
    json fits = json::array();
    for (const MassFit& f : h.fits) fits.push_back(fit_json(f));
    auto differences_json = [](const std::vector<ResponseChoiceDifference>& list) {
      json out = json::array();
      for (const ResponseChoiceDifference& d : list)
        out.push_back({{"concentration", d.concentration},
                       {"rmin_mpc", d.rmin_mpc},
                       {"mass_bias_difference", d.difference},
                       {"mass_bias_difference_err", d.difference_err}});
      return out;
    };
    haloes.push_back({{"mass", h.mass},
                      {"concentration", h.concentration},
                      {"lens_mode", std::string(to_string(h.mode))},
                      {"estimator", h.estimator},
                      {"headline", h.headline},
                      {"realisations", h.realisations},
                      {"realisation_ids", h.realisation_ids},
                      {"images", h.images},
                      {"images_all", h.images_all},
                      {"detections", h.detections},
                      {"covariance", h.covariance},
                      {"global_r_t", h.global_r_t},
                      {"smooth_response",
                       {{"a", h.smooth_response.a}, {"b_ln_theta", h.smooth_response.b},
                        {"usable", h.smooth_response.usable}}},
                      {"profile", profile},
                      {"g_x_over_g_t", h.g_x_over_g_t},
                      {"g_x_over_g_t_rotation0_only", h.g_x_over_g_t_single},
                      {"shear_bias",
                       {{"a", h.bias_a}, {"a_err", h.bias_a_err}, {"b", h.bias_b}, {"b_err", h.bias_b_err},
                        {"chi2", h.bias_chi2}, {"points", h.bias_points}, {"usable", h.bias_usable}}},
                      {"response_vs_radius", trend_json(h.response_radius, "theta")},
                      {"response_vs_kappa", trend_json(h.response_kappa, "kappa")},
                      {"fits", fits},
                      {"global_minus_per_bin", differences_json(h.global_minus_per_bin)},
                      {"smooth_minus_per_bin", differences_json(h.smooth_minus_per_bin)},
                      {"response_ratio_minus_no_kappa",
                       {{"value", h.response_ratio_minus_no_kappa},
                        {"err", h.response_ratio_minus_no_kappa_err},
                        {"paired_realisations", h.response_pairs}}},
                      {"response_ratio_model",
                       {{"value", h.response_ratio_model},
                        {"err", h.response_ratio_model_err},
                        {"kappa_inner", h.kappa_inner},
                        {"kappa_outer", h.kappa_outer}}},
                      {"simulate_seconds", h.simulate_seconds},
                      {"measure_seconds", h.measure_seconds}});
  }
  json across = json::array();
  for (const AcrossMasses& a : s.across_masses)
    across.push_back({{"estimator", a.estimator},
                      {"response", a.response},
                      {"concentration", a.concentration},
                      {"rmin_mpc", a.rmin_mpc},
                      {"masses", a.masses},
                      {"mean_mass_bias", a.mean_bias},
                      {"mean_mass_bias_err", a.mean_bias_err},
                      {"mass_bias_scatter", a.bias_scatter},
                      {"weighted_mean_mass_bias", a.weighted_mean_bias},
                      {"weighted_mean_mass_bias_err", a.weighted_mean_bias_err},
                      {"mean_of_realisation_means", a.mean_of_realisations}});
  auto response_json = [&s](int m) -> json {
    return {{"haloes", s.response_haloes[m]},           {"inner_outer_ratio", s.response_ratio_mean[m]},
            {"inner_outer_ratio_err", s.response_ratio_err[m]}, {"dr_dkappa", s.dr_dkappa_mean[m]},
            {"dr_dkappa_err", s.dr_dkappa_err[m]},
            {"pooled_line",
             {{"usable", s.response_model[m].usable},
              {"haloes", s.response_model[m].haloes},
              {"jackknife_units", s.response_model[m].units},
              {"intercept", s.response_model[m].intercept},
              {"intercept_err", s.response_model[m].intercept_err},
              {"slope", s.response_model[m].slope},
              {"slope_err", s.response_model[m].slope_err},
              {"chi2", s.response_model[m].chi2},
              {"dof", s.response_model[m].dof}}}};
  };
  json j = {{"command", "validate cluster"},
            {"fingerprint", s.fingerprint},
            {"size", c.size},
            {"pixel_scale", c.pixel_scale},
            {"noise_sigma", c.noise_sigma},
            {"density_arcmin2", c.density_arcmin2},
            {"z_lens", c.z_lens},
            {"z_source", c.z_source},
            {"seed", c.seed},
            {"realisations_requested", c.realisations},
            {"realisations_used", s.realisations_used},
            {"images_used", s.images_used},
            {"design", std::string(to_string(c.design))},
            {"rmin_mpc", c.rmin_mpc},
            {"cut_radii_mpc", c.cut_radii_mpc},
            {"estimator",
             {{"preset", c.fpfs.preset},
              {"snr_min", c.fpfs.snr_min},
              {"r2_min", c.fpfs.r2_min},
              {"settings", config::dump_yaml(config::Settings{c.fpfs, {}}, false)}}},
            {"bootstrap_resamples", c.bootstrap_resamples},
            {"reference_rmin_mpc", c.reference_rmin_mpc},
            {"mcmc_steps", c.mcmc_steps},
            {"haloes", haloes},
            {"across_masses", across},
            {"response_across_haloes", {{"exact", response_json(0)}, {"no-kappa", response_json(1)}}},
            {"shear_bias",
             {{"a", s.bias_a}, {"a_err", s.bias_a_err}, {"b", s.bias_b}, {"b_err", s.bias_b_err},
              {"chi2", s.bias_chi2}, {"points", s.bias_points}, {"usable", s.bias_usable}}},
            {"cost",
             {{"simulate_seconds", s.simulate_seconds},
              {"measure_seconds", s.measure_seconds},
              {"seconds_per_image", s.seconds_per_image},
              {"analysis_seconds", s.analysis_seconds}}}};
  if (run)
    j["run"] = {{"computed", run->computed}, {"resumed", run->resumed}, {"replaced_corrupt", run->replaced_corrupt},
                {"seconds", run->seconds}};
  return j.dump(2) + "\n";
}

std::string cluster_summary_text(const ClusterValidationSummary& s, const ClusterRunReport* run) {
  std::ostringstream o;
  o << "cluster validation: " << s.realisations_used << " realisations (" << s.images_used << " images), "
    << num(s.seconds_per_image, 3) << " s per image";
  if (run) o << "; this run computed " << run->computed << ", resumed " << run->resumed << " in " << num(run->seconds, 3) << " s";
  o << "\n";
  for (const ClusterHaloSummary& h : s.haloes) {
    o << "M200c " << num(h.mass) << " c " << num(h.concentration) << " [" << to_string(h.mode) << ", estimator "
      << h.estimator << "], " << h.realisations << " realisations, " << h.covariance << "\n";
    o << "  theta_lo theta_hi      g_t  g_t_err   g_true        m    m_err m_global   R_mean\n";
    for (const ClusterProfileBin& b : h.profile) {
      char line[200];
      std::snprintf(line, sizeof line, "  %8.1f %8.1f %8.5f %8.5f %8.5f %8.4f %8.4f %8.4f %8.4f\n", b.theta_lo,
                    b.theta_hi, b.g_t, b.g_t_err, b.g_true, b.m, b.m_err, b.m_global, b.r_t);
      o << line;
    }
    o << "  m = a + b g^2: a " << num(h.bias_a) << " +- " << num(h.bias_a_err) << ", b " << num(h.bias_b) << " +- "
      << num(h.bias_b_err) << " (" << h.bias_points << " bins)\n";
    o << "  |g_x|/|g_t| " << num(h.g_x_over_g_t) << " (rotation 0 alone " << num(h.g_x_over_g_t_single) << ")\n";
    const ResponseTrend& rr = h.response_radius;
    if (!rr.bins.empty())
      o << "  response inner/outer bin " << num(rr.bins.front().ratio_to_last) << " +- "
        << num(rr.bins.front().ratio_to_last_err) << "; dR/dkappa " << num(h.response_kappa.slope) << " +- "
        << num(h.response_kappa.slope_err) << "\n";
    if (std::isfinite(h.response_ratio_model))
      o << "  response inner/outer from the pooled R(kappa) line " << num(h.response_ratio_model) << " +- "
        << num(h.response_ratio_model_err) << " (annulus kappa " << num(h.kappa_inner) << " / " << num(h.kappa_outer)
        << ")\n";
    if (h.mode == ClusterLensMode::kExact && h.response_pairs > 0)
      o << "  response ratio exact - no-kappa " << num(h.response_ratio_minus_no_kappa) << " +- "
        << num(h.response_ratio_minus_no_kappa_err) << " (paired over " << h.response_pairs << " realisations)\n";
    for (const MassFit& f : h.fits)
      o << "  fit " << f.response << " response, c " << f.concentration << ", rmin " << num(f.rmin_mpc) << " Mpc: stack "
        << num(100 * f.stack_mass_bias, 3) << " +- " << num(100 * f.stack_mass_bias_err, 3) << "%, realisations " << num(100 * f.mean_mass_bias, 3) << " +- "
        << num(100 * f.mean_mass_bias_err, 3) << "% (scatter " << num(100 * f.mass_bias_scatter, 3) << "%, "
        << f.realisations_fitted << " fits)\n";
  }
  for (const AcrossMasses& a : s.across_masses)
    o << "all masses [" << a.estimator << "]: " << a.response << " response, c " << a.concentration << ", rmin " << num(a.rmin_mpc)
      << " Mpc: mean mass bias " << num(100 * a.mean_bias, 3) << " +- " << num(100 * a.mean_bias_err, 3)
      << "%, weighted (1/bootstrap variance) " << num(100 * a.weighted_mean_bias, 3) << " +- "
      << num(100 * a.weighted_mean_bias_err, 3) << "%, scatter between masses " << num(100 * a.bias_scatter, 3) << "% ("
      << a.masses << " masses)\n";
  for (int m = 0; m < 2; ++m)
    if (s.response_haloes[m] > 0)
      o << "all haloes [" << (m == 0 ? "exact" : "no-kappa") << "]: response inner/outer bin "
        << num(s.response_ratio_mean[m]) << " +- " << num(s.response_ratio_err[m]) << ", dR/dkappa "
        << num(s.dr_dkappa_mean[m]) << " +- " << num(s.dr_dkappa_err[m]) << " (" << s.response_haloes[m]
        << " haloes, inverse-variance mean)\n";
  for (int m = 0; m < 2; ++m)
    if (s.response_model[m].usable)
      o << "all haloes [" << (m == 0 ? "exact" : "no-kappa") << "]: pooled R(kappa) = " << num(s.response_model[m].intercept)
        << " +- " << num(s.response_model[m].intercept_err) << " + (" << num(s.response_model[m].slope) << " +- "
        << num(s.response_model[m].slope_err) << ") kappa, chi2 " << num(s.response_model[m].chi2, 3) << "/"
        << s.response_model[m].dof << " (" << s.response_model[m].haloes << " haloes, jackknife over "
        << s.response_model[m].units << " realisation indices)\n";
  o << "all masses: m = a + b g^2: a " << num(s.bias_a) << " +- " << num(s.bias_a_err) << ", b " << num(s.bias_b)
    << " +- " << num(s.bias_b_err) << " (" << s.bias_points << " bins)\n";
  return o.str();
}

}  // namespace anacal::validation
