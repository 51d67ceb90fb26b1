#include "anacal/proto_convert/fit.h"

#include <cstdlib>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/proto_convert/field_rules.h"
#include "anacal/proto_repeated.h"

namespace anacal::proto_convert {
namespace {

using core::ErrorCode;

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

v1::CovarianceRequest to_proto(const cov::CovarianceRequest& r) {
  v1::CovarianceRequest q;
  q.set_richness_lo(r.richness_lo);
  q.set_richness_hi(r.richness_hi);
  q.set_bins(r.bins);
  q.set_z_source(r.z_source);
  q.set_z_lens_min(r.z_lens_min);
  q.set_z_lens_max(r.z_lens_max);
  q.set_variant(r.variant);
  if (r.n_clusters) q.set_n_clusters(*r.n_clusters);
  if (r.mean_bias) q.set_mean_bias(*r.mean_bias);
  q.set_counts_z_min(r.counts_z_min);
  q.set_counts_z_max(r.counts_z_max);
  q.set_counts_z_shells(r.counts_z_shells);
  q.set_area_deg2(r.area_deg2);
  q.set_n_source(r.n_source);
  q.set_sigma_gamma(r.sigma_gamma);
  q.set_threads(r.threads);
  return q;
}

cov::CovarianceRequest from_proto(const v1::CovarianceRequest& in) {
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

v1::FitProfileRequest to_proto(const fit::ProfileFitRequest& r) {
  v1::FitProfileRequest q;
  auto* p = q.mutable_profile();
  p->set_source(r.profile_label);
  repeated::assign(p->mutable_theta_lo(), r.data.theta_lo);
  repeated::assign(p->mutable_theta_hi(), r.data.theta_hi);
  repeated::assign(p->mutable_g_t(), r.data.g_t);
  if (r.data.covariance.empty()) repeated::assign(p->mutable_sigma(), r.data.sigma);
  if (!r.data.covariance.empty()) {
    repeated::assign(q.mutable_covariance()->mutable_values(), r.data.covariance);
    q.set_covariance_label(r.covariance_label);
  }
  q.set_z_lens(r.z_lens);
  q.set_z_source(r.z_source);
  if (r.concentration == "free") {
    q.set_concentration(v1::CONCENTRATION_MODE_FREE);
  } else if (r.concentration == "relation") {
    q.set_concentration(v1::CONCENTRATION_MODE_RELATION);
  } else if (r.concentration.rfind("fixed:", 0) == 0) {
    q.set_concentration(v1::CONCENTRATION_MODE_FIXED);
    q.set_fixed_concentration(std::strtod(r.concentration.c_str() + 6, nullptr));
  } else {
    core::fail(ErrorCode::kInvalidArgument, "--concentration: '" + r.concentration + "' is not free, fixed:C or relation");
  }
  q.set_relation(r.relation);
  q.set_model(r.model);
  if (r.galaxy_model) {
    auto* n = q.mutable_nodes();
    n->set_source(r.galaxy_model_label);
    n->set_kind(r.galaxy_model->kind());
    for (std::size_t b = 0; b < r.galaxy_model->num_bins(); ++b) {
      n->add_theta_lo(r.galaxy_model->theta_lo(b));
      n->add_theta_hi(r.galaxy_model->theta_hi(b));
      for (const auto& node : r.galaxy_model->nodes(b)) {
        n->add_bin(static_cast<int>(b));
        n->add_theta(node.theta);
        n->add_weight(node.weight);
      }
    }
  }
  q.set_rmin_mpc(r.rmin_mpc);
  q.set_rmin_arcsec(r.rmin_arcsec);
  q.set_constants(r.constants);
  q.set_cosmology(r.cosmology);
  q.set_walkers(r.walkers);
  q.set_steps(r.steps);
  q.set_burn(r.burn);
  q.set_thin(r.thin);
  q.set_seed(r.seed);
  q.set_optimize_only(r.optimize_only);
  q.set_threads(r.threads);
  return q;
}

fit::ProfileFitRequest from_proto(const v1::FitProfileRequest& in, const CovarianceFileReader& read_covariance) {
  fit::ProfileFitRequest r;
  const auto& p = in.profile();
  r.profile_label = p.source().empty() ? "profile" : p.source();
  r.data.theta_lo = repeated::to_vector(p.theta_lo());
  r.data.theta_hi = repeated::to_vector(p.theta_hi());
  r.data.g_t = repeated::to_vector(p.g_t());
  r.data.sigma = repeated::to_vector(p.sigma());
  r.data.source = r.profile_label;
  const std::size_t n = r.data.g_t.size();
  if (n == 0) bad_field("profile: no bins");
  if (r.data.theta_lo.size() != n || r.data.theta_hi.size() != n)
    bad_field("profile: theta_lo, theta_hi and g_t have different lengths");
  if (!r.data.sigma.empty() && r.data.sigma.size() != n) bad_field("profile.sigma: " + std::to_string(r.data.sigma.size()) +
                                                             " values for " + std::to_string(n) + " bins");
  switch (in.covariance_source_case()) {
    case v1::FitProfileRequest::kCovariance:
      r.covariance_label = in.covariance_label().empty() ? "covariance" : in.covariance_label();
      r.data.covariance = repeated::to_vector(in.covariance().values());
      if (r.data.covariance.size() != n * n)
        bad_field("covariance: " + std::to_string(r.data.covariance.size()) + " values for " + std::to_string(n) + " bins (need n x n)");
      break;
    case v1::FitProfileRequest::kCovarianceServerPath:
      if (!read_covariance) core::fail(ErrorCode::kUnimplemented, "covariance_server_path: not accepted here");
      r.covariance_label = in.covariance_label().empty() ? in.covariance_server_path() : in.covariance_label();
      r.data.covariance = read_covariance(in.covariance_server_path(), n);
      break;
    case v1::FitProfileRequest::kCovarianceFor: break;  // the handler computes it
    default:
      if (r.data.sigma.empty()) bad_field("profile: no sigma per bin and no covariance");
  }
  if (!r.covariance_label.empty()) r.data.source = r.profile_label + " with " + r.covariance_label;
  r.z_lens = in.z_lens();
  r.z_source = in.z_source();
  switch (in.concentration()) {
    case v1::CONCENTRATION_MODE_UNSPECIFIED:
    case v1::CONCENTRATION_MODE_FREE: r.concentration = "free"; break;
    case v1::CONCENTRATION_MODE_FIXED: r.concentration = "fixed:" + core::format_shortest(in.fixed_concentration()); break;
    case v1::CONCENTRATION_MODE_RELATION: r.concentration = "relation"; break;
    default: bad_field("concentration: unknown mode " + std::to_string(in.concentration()));
  }
  if (!in.relation().empty()) r.relation = in.relation();
  if (!in.model().empty()) r.model = in.model();
  if (r.model == "galaxies") {
    const auto& nodes = in.nodes();
    if (nodes.bin_size() != nodes.theta_size() || nodes.bin_size() != nodes.weight_size())
      bad_field("nodes: bin, theta and weight have different lengths");
    if (nodes.bin_size() == 0) bad_field("nodes: model galaxies needs the node table");
    std::vector<double> lo = repeated::to_vector(nodes.theta_lo());
    std::vector<double> hi = repeated::to_vector(nodes.theta_hi());
    if (lo.empty()) lo = r.data.theta_lo, hi = r.data.theta_hi;
    if (lo.size() != hi.size()) bad_field("nodes: theta_lo and theta_hi have different lengths");
    std::vector<std::vector<analysis::ModelNode>> per_bin(lo.size());
    for (int i = 0; i < nodes.bin_size(); ++i) {
      const int b = nodes.bin(i);
      if (b < 0 || static_cast<std::size_t>(b) >= per_bin.size()) bad_field("nodes.bin: " + std::to_string(b) + " is out of range");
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

void to_proto(const fit::FitSummary& s, v1::FitProfileResponse& out) {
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

}  // namespace anacal::proto_convert
