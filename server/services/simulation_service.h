#pragma once
// anacal.v1.SimulationService: SimulateField runs core/pipeline's simulate_field (what
// `anacal-cli simulate ... --local` runs) in an Admission slot with the call's stop token, then
// streams the FITS files as FileChunks (written to a temporary directory in the spool, streamed,
// removed) or writes them under output.server_output_path (PathPolicy). Events: progress*,
// file chunks*, summary.
#include <filesystem>
#include <memory>
#include <string>

#include "anacal/v1/simulate.grpc.pb.h"
#include "service_cores.h"
#include "service_env.h"

namespace anacal::server {

class SimulationServiceImpl final : public v1::SimulationService::Service {
 public:
  explicit SimulationServiceImpl(const ServiceEnv& env, std::shared_ptr<SimulationCore> core = default_simulation_core());

  grpc::Status SimulateField(grpc::ServerContext* context, const v1::SimulateFieldRequest* request,
                             grpc::ServerWriter<v1::SimulateEvent>* writer) override;

 private:
  const ServiceEnv& env_;
  std::shared_ptr<SimulationCore> core_;
};

// The files of a simulation named from a stem in `dir`: STEM.fits, STEM_noise.fits,
// STEM_truth.fits, STEM_psf.fits (only the parts the request asks for).
pipeline::SimulationPaths simulation_paths(const pipeline::SimulationRequest& request, const std::filesystem::path& dir,
                                           const std::string& stem, bool overwrite);
// kInvalidArgument for a stem with a path separator or "..".
std::string checked_stem(const std::string& stem, const std::string& fallback);

// The summary of a finished simulation (counts, timings, image header cards).
v1::SimulateSummary simulation_summary(const pipeline::SimulationResult& result);

}  // namespace anacal::server
