// `anacal-cli simulate cluster|constant-shear` through anacald: the options become a
// SimulateFieldRequest with every value explicit, the streamed FITS bytes become the local files
// (StreamedFiles: atomic, size and SHA-256 checked), and the summary line is the --local one.
#include <filesystem>

#include "anacal/core/error.h"
#include "anacal/proto_convert/simulate.h"
#include "anacal/v1/simulate.grpc.pb.h"
#include "remote/remote.h"
#include "remote_files.h"
#include "simulate_remote.h"

namespace anacal::cli {
void run_simulate_remote(const pipeline::SimulationRequest& request, const pipeline::SimulationPaths& paths,
                         const GlobalOptions& global) {
  pipeline::validate_simulation_request(request);  // the same refusals as --local, before connecting
  std::map<std::string, std::string> targets = {{"image", paths.image}};
  if (!paths.noise_image.empty()) targets["noise_image"] = paths.noise_image;
  if (!paths.truth.empty()) targets["truth"] = paths.truth;
  if (!paths.psf.empty()) targets["psf"] = paths.psf;
  StreamedFiles files(targets, paths.overwrite);

  auto stub = v1::SimulationService::NewStub(remote::make_channel(global.remote));
  remote::Call call(global.remote, std::chrono::hours(6));
  remote::ProgressDisplay display(global.remote.progress, global.quiet);
  auto reader = stub->SimulateField(&call.context(), proto_convert::to_proto(request));
  v1::SimulateEvent event;
  v1::SimulateSummary summary;
  while (reader->Read(&event)) {
    if (event.has_progress()) display.progress(event.progress());
    if (event.has_log()) display.log(event.log());
    if (event.has_file()) files.add(event.file());
    if (event.has_summary()) summary = event.summary();
  }
  const grpc::Status status = reader->Finish();
  display.finish();
  remote::check(status, "SimulateField", global.remote);
  files.commit_all();

  pipeline::SimulationResult counts;
  counts.sources = summary.sources();
  counts.rendered = summary.rendered();
  counts.in_field = summary.in_field();
  counts.lensing_seconds = summary.lensing_s();
  counts.render_seconds = summary.render_s();
  counts.noise_seconds = summary.noise_s();
  counts.total_seconds = summary.timings().compute_s();
  note(global, pipeline::simulation_summary_line(request, counts, paths.image));
}

}  // namespace anacal::cli
