#include "fit_remote.h"

#include <cstdlib>

#include "anacal/core/error.h"
#include "anacal/v1/fit.grpc.pb.h"
#include "anacal/proto_repeated.h"
#include "remote/remote.h"

namespace anacal::cli {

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
    core::fail(core::ErrorCode::kInvalidArgument, "--concentration: '" + r.concentration + "' is not free, fixed:C or relation");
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

v1::CovarianceResponse covariance_remote(const cov::CovarianceRequest& request, const GlobalOptions& global) {
  auto stub = v1::FitService::NewStub(remote::make_channel(global.remote));
  remote::Call call(global.remote, std::chrono::minutes(30));
  v1::CovarianceResponse response;
  remote::check(stub->ComputeCovariance(&call.context(), to_proto(request), &response), "ComputeCovariance", global.remote);
  return response;
}

v1::FitProfileResponse fit_profile_remote(const fit::ProfileFitRequest& request, const GlobalOptions& global,
                                          const fit::ReportNotes& notes) {
  v1::FitProfileRequest q = to_proto(request);
  for (const auto& [key, value] : notes) {
    auto* n = q.add_notes();
    n->set_key(key);
    n->set_value(value);
  }
  auto stub = v1::FitService::NewStub(remote::make_channel(global.remote));
  remote::Call call(global.remote, std::chrono::hours(2));
  v1::FitProfileResponse response;
  remote::check(stub->FitProfile(&call.context(), q, &response), "FitProfile", global.remote);
  return response;
}

v1::FitBiasResponse fit_bias_remote(std::span<const double> g_true, std::span<const double> m,
                                    std::span<const double> sigma_m, bool relative_sigma, const std::string& source,
                                    const GlobalOptions& global) {
  v1::FitBiasRequest q;
  repeated::assign(q.mutable_g_true(), g_true);
  repeated::assign(q.mutable_m(), m);
  repeated::assign(q.mutable_sigma_m(), sigma_m);
  q.set_relative_sigma(relative_sigma);
  q.set_source(source);
  auto stub = v1::FitService::NewStub(remote::make_channel(global.remote));
  remote::Call call(global.remote, std::chrono::minutes(10));
  v1::FitBiasResponse response;
  remote::check(stub->FitBias(&call.context(), q, &response), "FitBias", global.remote);
  return response;
}

}  // namespace anacal::cli
