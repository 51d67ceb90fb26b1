#pragma once
// The remote paths of `anacal-cli covariance`, `fit profile|catalog` and `fit bias`: the request
// the command built for the core goes to anacald's FitService instead (data read locally and sent
// inline), and the response carries the very reports the core's report writers produce, so the
// command prints `response.json()` / `response.text()` (or writes `response.csv()`) unchanged.
#include <span>
#include <string>

#include "anacal/cov/covariance_request.h"
#include "anacal/fit/fit_report.h"
#include "anacal/fit/fit_request.h"
#include "anacal/v1/fit.pb.h"
#include "commands.h"

namespace anacal::cli {

v1::CovarianceResponse covariance_remote(const cov::CovarianceRequest& request, const GlobalOptions& global);
// `notes`: the extra report lines (fit catalog passes its inputs, as to fit_summary_json).
v1::FitProfileResponse fit_profile_remote(const fit::ProfileFitRequest& request, const GlobalOptions& global,
                                          const fit::ReportNotes& notes = {});
v1::FitBiasResponse fit_bias_remote(std::span<const double> g_true, std::span<const double> m,
                                    std::span<const double> sigma_m, bool relative_sigma, const std::string& source,
                                    const GlobalOptions& global);

}  // namespace anacal::cli
