#pragma once
// `anacal-cli jobs submit-measure|submit-simulate|list|get|cancel|watch`: anacald's JobService.
#include "commands.h"

namespace anacal::cli {

void register_jobs(CLI::App& app, const GlobalOptions& global);

}  // namespace anacal::cli
