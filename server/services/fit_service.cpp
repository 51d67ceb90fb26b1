#include "fit_service.h"

#include <array>
#include <chrono>

#include "anacal/core/clock.h"
#include "anacal/proto_convert/fit.h"
#include "anacal/core/error.h"
#include "anacal/fit/fit_report.h"
#include "call_stop.h"
#include "proto_convert.h"
#include "status_mapping.h"

namespace anacal::server {
namespace {

using core::ErrorCode;

int share(int asked, int slot_threads) { return asked <= 0 || asked > slot_threads ? slot_threads : asked; }

// Runs `work(threads)` in an Admission slot with errors mapped to a status.
template <class Work>
grpc::Status admitted(const ServiceEnv& env, grpc::ServerContext* context, const char* what, int asked, Work&& work) {
  CallStop stop(context, env.shutdown);
  try {
    int threads = asked;
    Admission::Slot slot;
    if (env.admission) {
      slot = env.admission->acquire(stop.token(), context ? context->deadline() : Admission::Clock::time_point::max());
      threads = share(asked, slot.threads());
    }
    work(threads);
    if (const auto why = stop.stop_error()) return to_grpc_status(*why);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception(env.logger, stop, what, what);
  }
}

}  // namespace

FitServiceImpl::FitServiceImpl(const ServiceEnv& env, std::shared_ptr<FitCore> core) : env_(env), core_(std::move(core)) {}

void run_covariance(FitCore& core, const v1::CovarianceRequest& request, int threads, v1::CovarianceResponse& response) {
  const auto t0 = std::chrono::steady_clock::now();
  cov::CovarianceRequest r = proto_convert::from_proto(request);
  r.threads = threads;
  const cov::CovarianceResult c = core.covariance(r);
  response.set_n(static_cast<int>(c.n));
  for (std::size_t i = 0; i + 1 < c.edges_arcsec.size(); ++i) {
    response.add_theta_lo(c.edges_arcsec[i]);
    response.add_theta_hi(c.edges_arcsec[i + 1]);
  }
  for (double v : c.total) response.add_matrix(v);
  response.set_n_clusters(c.n_clusters);
  response.set_mean_bias(c.mean_bias);
  response.set_counts_from_halo(c.counts_from_halo);
  response.set_csv(cov::covariance_csv(c));
  response.set_json(cov::covariance_json(c));
  response.set_seconds(core::seconds_since(t0));
}

void run_fit_profile(FitCore& core, const ServiceEnv& env, const v1::FitProfileRequest& request, int threads,
                     v1::FitProfileResponse& response) {
  fit::ProfileFitRequest r = profile_fit_request(request, env);
  fit::check_fit_settings(r);
  if (request.covariance_source_case() == v1::FitProfileRequest::kCovarianceFor) {
    v1::CovarianceResponse c;
    run_covariance(core, request.covariance_for(), threads, c);
    if (static_cast<std::size_t>(c.n()) != r.data.g_t.size())
      core::fail(ErrorCode::kInvalidArgument, "covariance_for: the covariance has " + std::to_string(c.n()) +
                                                  " bins, the profile has " + std::to_string(r.data.g_t.size()));
    r.data.covariance.assign(c.matrix().begin(), c.matrix().end());
    if (r.covariance_label.empty())
      r.covariance_label = request.covariance_label().empty() ? "richness bin [" + std::to_string(request.covariance_for().richness_lo()) + ", " +
                                                                     std::to_string(request.covariance_for().richness_hi()) + ")"
                                                               : request.covariance_label();
    r.data.source = r.profile_label + " with " + r.covariance_label;
  }
  r.threads = threads;
  const fit::FitSummary s = core.fit_profile(r);
  response.set_request_id(request.request_id());
  proto_convert::to_proto(s, response);
  fit::ReportNotes notes;
  for (const auto& n : request.notes()) notes.emplace_back(n.key(), n.value());
  response.set_json(fit::fit_summary_json(s, r, notes));
  response.set_text(fit::fit_summary_text(s, notes));
}

grpc::Status FitServiceImpl::FitProfile(grpc::ServerContext* context, const v1::FitProfileRequest* request,
                                        v1::FitProfileResponse* response) {
  return admitted(env_, context, "FitProfile", request->threads(),
                  [&](int threads) { run_fit_profile(*core_, env_, *request, threads, *response); });
}

grpc::Status FitServiceImpl::ComputeCovariance(grpc::ServerContext* context, const v1::CovarianceRequest* request,
                                               v1::CovarianceResponse* response) {
  return admitted(env_, context, "ComputeCovariance", request->threads(),
                  [&](int threads) { run_covariance(*core_, *request, threads, *response); });
}

grpc::Status FitServiceImpl::FitBias(grpc::ServerContext* context, const v1::FitBiasRequest* request,
                                     v1::FitBiasResponse* response) {
  return admitted(env_, context, "FitBias", 1, [&](int) {
    const std::string source = request->source().empty() ? "bias table" : request->source();
    const std::vector<double> g(request->g_true().begin(), request->g_true().end());
    const std::vector<double> m(request->m().begin(), request->m().end());
    const std::vector<double> s(request->sigma_m().begin(), request->sigma_m().end());
    if (g.size() != m.size() || g.size() != s.size())
      core::fail(ErrorCode::kInvalidArgument, source + ": g_true, m and sigma_m have different lengths");
    const fit::BiasFitSummary r = core_->fit_bias(g, m, s, source);
    const bool rel = request->relative_sigma();
    response->set_a(r.a);
    response->set_b(r.b);
    const std::array<double, 4> cov = rel ? std::array<double, 4>{r.scaled_cov_aa, r.scaled_cov_ab, r.scaled_cov_ab, r.scaled_cov_bb}
                                          : std::array<double, 4>{r.cov_aa, r.cov_ab, r.cov_ab, r.cov_bb};
    for (double v : cov) response->add_covariance(v);
    response->set_chi2(r.chi2);
    response->set_dof(r.dof);
    response->set_json(fit::bias_fit_json(r, rel, source));
    response->set_text(fit::bias_fit_text(r, rel));
  });
}

}  // namespace anacal::server
