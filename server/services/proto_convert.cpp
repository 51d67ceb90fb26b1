#include "proto_convert.h"

#include <charconv>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/fit/fit_io.h"
#include "anacal/proto_repeated.h"

namespace anacal::server {
namespace {

using core::ErrorCode;

[[noreturn]] void bad(const std::string& message) { core::fail(ErrorCode::kInvalidArgument, message); }

template <class T>
T or_default(T value, T fallback) {
  return value == T{} ? fallback : value;
}

std::string input_path(const v1::ImageSource& source, const ServiceEnv& env, const std::string& field) {
  if (source.has_server_path()) return env.paths.input(source.server_path()).string();
  if (source.has_upload_id())
    core::fail(ErrorCode::kUnimplemented, field + ": uploads are not accepted here; give a server_path");
  bad(field + ": no server_path given");
}

}  // namespace

pipeline::SimulationRequest simulation_request(const v1::SimulateFieldRequest& in, const ServiceEnv& env) {
  pipeline::SimulationRequest r;
  const auto& f = in.field();
  switch (in.kind_case()) {
    case v1::SimulateFieldRequest::kCluster: {
      r.kind = pipeline::SimulationKind::kCluster;
      const auto& c = in.cluster();
      r.mass = or_default(c.mass(), 1e15);
      r.concentration = c.concentration();
      r.z_lens = or_default(c.z_lens(), 0.25);
      r.z_source = or_default(c.z_source(), 1.0);
      switch (c.lens_mode()) {
        case v1::LENS_MODE_XLENS: r.lens_mode = "xlens"; break;
        case v1::LENS_MODE_NO_KAPPA: r.lens_mode = "no-kappa"; break;
        case v1::LENS_MODE_XLENS_NO_KAPPA: r.lens_mode = "xlens-no-kappa"; break;
        case v1::LENS_MODE_UNSPECIFIED:
        case v1::LENS_MODE_EXACT: r.lens_mode = "exact"; break;
        default: bad("cluster.lens_mode: unknown value " + std::to_string(c.lens_mode()));
      }
      r.halo_x = c.halo_x();
      r.halo_y = c.halo_y();
      r.size = or_default<std::int64_t>(f.size(), 5000);
      break;
    }
    case v1::SimulateFieldRequest::kConstantShear: {
      r.kind = pipeline::SimulationKind::kConstantShear;
      const auto& s = in.constant_shear();
      r.g = s.g();
      r.component = or_default(s.component(), 1);
      r.sign = s.sign().empty() ? "+" : s.sign();
      r.kappa = s.kappa();
      r.size = or_default<std::int64_t>(f.size(), 4000);
      break;
    }
    default: bad("kind: give cluster or constant_shear");
  }
  r.seed = f.seed();
  r.rotation = f.rotation();
  switch (f.twin()) {
    case v1::TWIN_UNSPECIFIED:
    case v1::TWIN_SCENE: r.twin = "scene"; break;
    case v1::TWIN_SHAPE: r.twin = "shape"; break;
    default: bad("field.twin: unknown value " + std::to_string(f.twin()));
  }
  r.shear_sign = or_default(f.shear_sign(), 1);
  switch (f.layout()) {
    case v1::LAYOUT_UNSPECIFIED:
    case v1::LAYOUT_RANDOM: r.layout = "random"; break;
    case v1::LAYOUT_RANDOM_DISK: r.layout = "random_disk"; break;
    case v1::LAYOUT_GRID: r.layout = "grid"; break;
    case v1::LAYOUT_HEX: r.layout = "hex"; break;
    default: bad("field.layout: unknown value " + std::to_string(f.layout()));
  }
  switch (f.population()) {
    case v1::POPULATION_UNSPECIFIED:
    case v1::POPULATION_CATSIM: r.population = "catsim"; break;
    case v1::POPULATION_FIXED: r.population = "fixed"; break;
    case v1::POPULATION_CATALOG:
      r.population = "catalog";
      r.catalog_path = input_path(f.catalog(), env, "field.catalog");
      break;
    default: bad("field.population: unknown value " + std::to_string(f.population()));
  }
  switch (f.fixed_morphology()) {
    case v1::MORPHOLOGY_UNSPECIFIED:
    case v1::MORPHOLOGY_EXPONENTIAL: r.fixed_morphology = "exp"; break;
    case v1::MORPHOLOGY_DEVAUCOULEURS: r.fixed_morphology = "dev"; break;
    case v1::MORPHOLOGY_BULGE_DISK: r.fixed_morphology = "bd"; break;
    default: bad("field.fixed_morphology: unknown value " + std::to_string(f.fixed_morphology()));
  }
  r.fixed_hlr = or_default(f.fixed_hlr(), 0.5);
  r.fixed_mag = f.has_fixed_mag() ? f.fixed_mag() : 17.0;
  r.density = f.density();
  r.spacing = or_default(f.spacing(), 12.0);
  r.pixel_centres = f.pixel_centres();
  r.pixel_scale = or_default(f.pixel_scale(), 0.2);
  r.psf_fwhm = or_default(f.psf_fwhm(), 0.8);
  r.psf_beta = or_default(f.psf_beta(), 2.5);
  r.noise_sigma = f.has_noise_sigma() ? f.noise_sigma() : 0.59574;
  r.noise_image = f.noise_image();
  r.truth = f.truth();
  r.psf_image = f.psf_image();
  r.float64 = f.float64();
  r.threads = in.threads();
  r.max_pixels = env.limits.max_pixels;
  pipeline::validate_simulation_request(r);
  return r;
}

cov::CovarianceRequest covariance_request(const v1::CovarianceRequest& in) {
  cov::CovarianceRequest r;
  if (in.richness_lo() != 0 || in.richness_hi() != 0) {
    r.richness_lo = in.richness_lo();
    r.richness_hi = in.richness_hi();
  }
  if (!in.bins().empty()) r.bins = in.bins();
  r.z_source = or_default(in.z_source(), r.z_source);
  r.z_lens_min = or_default(in.z_lens_min(), r.z_lens_min);
  r.z_lens_max = or_default(in.z_lens_max(), r.z_lens_max);
  if (!in.variant().empty()) r.variant = in.variant();
  if (in.has_n_clusters()) r.n_clusters = in.n_clusters();
  if (in.has_mean_bias()) r.mean_bias = in.mean_bias();
  r.counts_z_min = or_default(in.counts_z_min(), r.counts_z_min);
  r.counts_z_max = or_default(in.counts_z_max(), r.counts_z_max);
  r.counts_z_shells = or_default(in.counts_z_shells(), r.counts_z_shells);
  r.area_deg2 = or_default(in.area_deg2(), r.area_deg2);
  r.n_source = or_default(in.n_source(), r.n_source);
  r.sigma_gamma = or_default(in.sigma_gamma(), r.sigma_gamma);
  r.threads = in.threads();
  return r;
}

fit::ProfileFitRequest profile_fit_request(const v1::FitProfileRequest& in, const ServiceEnv& env) {
  fit::ProfileFitRequest r;
  const auto& p = in.profile();
  r.profile_label = p.source().empty() ? "profile" : p.source();
  r.data.theta_lo = repeated::to_vector(p.theta_lo());
  r.data.theta_hi = repeated::to_vector(p.theta_hi());
  r.data.g_t = repeated::to_vector(p.g_t());
  r.data.sigma = repeated::to_vector(p.sigma());
  r.data.source = r.profile_label;
  const std::size_t n = r.data.g_t.size();
  if (n == 0) bad("profile: no bins");
  if (r.data.theta_lo.size() != n || r.data.theta_hi.size() != n)
    bad("profile: theta_lo, theta_hi and g_t have different lengths");
  if (!r.data.sigma.empty() && r.data.sigma.size() != n) bad("profile.sigma: " + std::to_string(r.data.sigma.size()) +
                                                             " values for " + std::to_string(n) + " bins");
  switch (in.covariance_source_case()) {
    case v1::FitProfileRequest::kCovariance:
      r.covariance_label = in.covariance_label().empty() ? "covariance" : in.covariance_label();
      r.data.covariance = repeated::to_vector(in.covariance().values());
      if (r.data.covariance.size() != n * n)
        bad("covariance: " + std::to_string(r.data.covariance.size()) + " values for " + std::to_string(n) + " bins (need n x n)");
      break;
    case v1::FitProfileRequest::kCovarianceServerPath: {
      const std::string path = env.paths.input(in.covariance_server_path()).string();
      r.covariance_label = in.covariance_label().empty() ? in.covariance_server_path() : in.covariance_label();
      r.data.covariance = fit::read_covariance_csv(path, n);
      break;
    }
    case v1::FitProfileRequest::kCovarianceFor: break;  // the handler computes it
    default:
      if (r.data.sigma.empty()) bad("profile: no sigma per bin and no covariance");
  }
  if (!r.covariance_label.empty()) r.data.source = r.profile_label + " with " + r.covariance_label;
  r.z_lens = in.z_lens();
  r.z_source = in.z_source();
  switch (in.concentration()) {
    case v1::CONCENTRATION_MODE_UNSPECIFIED:
    case v1::CONCENTRATION_MODE_FREE: r.concentration = "free"; break;
    case v1::CONCENTRATION_MODE_FIXED: r.concentration = "fixed:" + core::format_shortest(in.fixed_concentration()); break;
    case v1::CONCENTRATION_MODE_RELATION: r.concentration = "relation"; break;
    default: bad("concentration: unknown mode " + std::to_string(in.concentration()));
  }
  if (!in.relation().empty()) r.relation = in.relation();
  if (!in.model().empty()) r.model = in.model();
  if (r.model == "galaxies") {
    const auto& nodes = in.nodes();
    if (nodes.bin_size() != nodes.theta_size() || nodes.bin_size() != nodes.weight_size())
      bad("nodes: bin, theta and weight have different lengths");
    if (nodes.bin_size() == 0) bad("nodes: model galaxies needs the node table");
    std::vector<double> lo = repeated::to_vector(nodes.theta_lo());
    std::vector<double> hi = repeated::to_vector(nodes.theta_hi());
    if (lo.empty()) lo = r.data.theta_lo, hi = r.data.theta_hi;
    if (lo.size() != hi.size()) bad("nodes: theta_lo and theta_hi have different lengths");
    std::vector<std::vector<analysis::ModelNode>> per_bin(lo.size());
    for (int i = 0; i < nodes.bin_size(); ++i) {
      const int b = nodes.bin(i);
      if (b < 0 || static_cast<std::size_t>(b) >= per_bin.size()) bad("nodes.bin: " + std::to_string(b) + " is out of range");
      per_bin[b].push_back({nodes.theta(i), nodes.weight(i)});
    }
    r.galaxy_model_label = nodes.source().empty() ? r.profile_label + ".model" : nodes.source();
    r.galaxy_model = analysis::ProfileModel::from_nodes(lo, hi, per_bin, nodes.kind().empty() ? "nodes" : nodes.kind());
  }
  r.rmin_mpc = in.rmin_mpc();
  r.rmin_arcsec = in.rmin_arcsec();
  if (!in.constants().empty()) r.constants = in.constants();
  if (!in.cosmology().empty()) r.cosmology = in.cosmology();
  r.walkers = or_default(in.walkers(), 32);
  r.steps = or_default(in.steps(), 10000);
  r.burn = in.has_burn() ? in.burn() : 5000;
  r.thin = or_default(in.thin(), 1);
  r.seed = in.seed();
  r.optimize_only = in.optimize_only();
  r.threads = in.threads();
  return r;
}

namespace {
void fill_parameter(const fit::ParameterSummary& s, v1::ParameterSummary& p) {
  p.set_name(s.name);
  p.set_free(s.free);
  p.set_best_fit(s.best_fit);
  p.set_median(s.median);
  p.set_p16(s.p16);
  p.set_p84(s.p84);
  p.set_mean(s.mean);
  p.set_stddev(s.stddev);
}
}  // namespace

void fill_fit_response(const fit::FitSummary& s, v1::FitProfileResponse& out) {
  out.set_usable(s.usable);
  out.set_converged(s.converged);
  out.set_message(s.message);
  out.set_concentration_model(s.concentration_model);
  fill_parameter(s.log10_mass, *out.mutable_log10_mass());
  fill_parameter(s.concentration, *out.mutable_concentration());
  out.set_correlation(s.correlation);
  out.set_chi2(s.chi2);
  out.set_dof(s.dof);
  out.set_chi2_per_dof(s.chi2_per_dof);
  repeated::assign(out.mutable_bins_used(), s.bins_used);
  out.set_scale_cut_arcsec(s.scale_cut_arcsec);
  out.set_mean_acceptance(s.mean_acceptance);
  repeated::assign(out.mutable_autocorr_time(), s.autocorr_time);
  out.set_effective_samples(s.effective_samples);
  out.set_samples(static_cast<std::int64_t>(s.samples));
  out.set_walkers(s.walkers);
  out.set_steps(s.steps);
  out.set_burn(s.burn);
  out.set_thin(s.thin);
  out.set_threads(s.threads);
  out.set_seed(s.seed);
  out.set_total_s(s.total_seconds);
}

}  // namespace anacal::server
