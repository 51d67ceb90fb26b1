// Placeholder until the CLI's shared remote layer (client/cli/remote/) is committed.
#include "anacal/core/error.h"
#include "simulate_remote.h"

namespace anacal::cli {

void run_simulate_remote(const pipeline::SimulationRequest&, const pipeline::SimulationPaths&, const GlobalOptions&) {
  core::fail(core::ErrorCode::kUnavailable, "simulating through anacald is not available in this build yet; run with --local");
}

}  // namespace anacal::cli
