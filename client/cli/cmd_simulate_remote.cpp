// `anacal-cli simulate cluster|constant-shear` through anacald: the options become a
// SimulateFieldRequest with every value explicit, the streamed FITS bytes become the local files
// (StreamedFiles: atomic, size and SHA-256 checked), and the summary line is the --local one.
#include <filesystem>

#include "anacal/core/error.h"
#include "anacal/v1/simulate.grpc.pb.h"
#include "remote/remote.h"
#include "remote_files.h"
#include "simulate_remote.h"

namespace anacal::cli {
namespace {

v1::SimulateFieldRequest to_proto(const pipeline::SimulationRequest& r) {
  v1::SimulateFieldRequest q;
  auto* f = q.mutable_field();
  f->set_size(r.size);
  f->set_seed(r.seed);
  f->set_rotation(r.rotation);
  f->set_twin(r.twin == "shape" ? v1::TWIN_SHAPE : v1::TWIN_SCENE);
  f->set_shear_sign(r.shear_sign);
  f->set_layout(r.layout == "grid"          ? v1::LAYOUT_GRID
                : r.layout == "hex"         ? v1::LAYOUT_HEX
                : r.layout == "random_disk" ? v1::LAYOUT_RANDOM_DISK
                                            : v1::LAYOUT_RANDOM);
  f->set_population(r.population == "fixed"     ? v1::POPULATION_FIXED
                    : r.population == "catalog" ? v1::POPULATION_CATALOG
                                                : v1::POPULATION_CATSIM);
  // The server reads the catalogue from its own file system (shared storage, allowed roots).
  if (r.population == "catalog") f->mutable_catalog()->set_server_path(std::filesystem::absolute(r.catalog_path).string());
  f->set_fixed_morphology(r.fixed_morphology == "dev" ? v1::MORPHOLOGY_DEVAUCOULEURS
                          : r.fixed_morphology == "bd" ? v1::MORPHOLOGY_BULGE_DISK
                                                       : v1::MORPHOLOGY_EXPONENTIAL);
  f->set_fixed_hlr(r.fixed_hlr);
  f->set_fixed_mag(r.fixed_mag);
  f->set_density(r.density);
  f->set_spacing(r.spacing);
  f->set_pixel_centres(r.pixel_centres);
  f->set_pixel_scale(r.pixel_scale);
  f->set_psf_fwhm(r.psf_fwhm);
  f->set_psf_beta(r.psf_beta);
  f->set_noise_sigma(r.noise_sigma);
  f->set_noise_image(r.noise_image);
  f->set_truth(r.truth);
  f->set_psf_image(r.psf_image);
  f->set_float64(r.float64);
  if (r.kind == pipeline::SimulationKind::kCluster) {
    auto* c = q.mutable_cluster();
    c->set_mass(r.mass);
    c->set_concentration(r.concentration);
    c->set_z_lens(r.z_lens);
    c->set_z_source(r.z_source);
    c->set_lens_mode(r.lens_mode == "xlens"            ? v1::LENS_MODE_XLENS
                     : r.lens_mode == "no-kappa"       ? v1::LENS_MODE_NO_KAPPA
                     : r.lens_mode == "xlens-no-kappa" ? v1::LENS_MODE_XLENS_NO_KAPPA
                                                       : v1::LENS_MODE_EXACT);
    c->set_halo_x(r.halo_x);
    c->set_halo_y(r.halo_y);
  } else {
    auto* s = q.mutable_constant_shear();
    s->set_g(r.g);
    s->set_component(r.component);
    s->set_sign(r.sign);
    s->set_kappa(r.kappa);
  }
  q.mutable_output()->set_format(v1::OUTPUT_FORMAT_FITS);
  q.set_threads(r.threads);
  return q;
}

}  // namespace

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
  auto reader = stub->SimulateField(&call.context(), to_proto(request));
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
