#pragma once
// The reports of the fits, as `anacal-cli fit ...` prints them and the server returns them (one
// implementation, byte for byte the same text). JSON strings end with a newline.
#include <string>
#include <utility>
#include <vector>

#include "anacal/fit/bias_fit.h"
#include "anacal/fit/fit_request.h"

namespace anacal::fit {

// Extra "key": "value" pairs of a report (fit catalog adds its inputs), in order.
using ReportNotes = std::vector<std::pair<std::string, std::string>>;

// `fit profile --format json`: the summary, the request's inputs, timings and the version, indented
// by 2. `notes` are appended as string members after "covariance".
std::string fit_summary_json(const FitSummary& summary, const ProfileFitRequest& request, const ReportNotes& notes = {});
// `fit profile` (text): FitSummary::brief_report, then one "  key: value" line per note.
std::string fit_summary_text(const FitSummary& summary, const ReportNotes& notes = {});

// `fit bias --format json|text`; relative_sigma selects the χ²/dof-scaled covariance.
std::string bias_fit_json(const BiasFitSummary& summary, bool relative_sigma, const std::string& table_label);
std::string bias_fit_text(const BiasFitSummary& summary, bool relative_sigma);

}  // namespace anacal::fit
