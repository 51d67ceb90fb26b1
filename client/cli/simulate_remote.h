#pragma once
// `anacal-cli simulate cluster|constant-shear` without --local: the request goes to anacald's
// SimulationService and the streamed FITS bytes are written locally (atomically, sha256-checked).
#include "anacal/pipeline/simulate.h"
#include "commands.h"

namespace anacal::cli {

void run_simulate_remote(const pipeline::SimulationRequest& request, const pipeline::SimulationPaths& paths,
                         const GlobalOptions& global);

}  // namespace anacal::cli
