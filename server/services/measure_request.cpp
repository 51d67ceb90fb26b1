#include "measure_request.h"

#include <cmath>

#include "anacal/config/config_builder.h"
#include "anacal/proto_convert/estimator.h"
#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/psf/grid_psf.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using core::fail;

// Mask and variance planes of the image's own file (ImageSource.mask_hdu, mask_bits, weight_hdu):
// what `measure --local --mask-hdu/--variance-hdu/--mask-bits` reads (pipeline/masking.h). The file
// is the image (already through the path policy or verified as an upload), so is its digest.
void add_image_planes(const v1::ImageSource& image, const MeasureInput& in, pipeline::MaskInputs& m) {
  if (!image.mask_hdu().empty()) {
    m.mask_path = in.path;
    m.mask_hdu = io::HduSelector::parse(image.mask_hdu());
    m.mask_sha256 = in.sha256;
    if (image.mask_bits() != 0) m.mask_bits = std::to_string(image.mask_bits());
  } else if (image.mask_bits() != 0) {
    fail(ErrorCode::kInvalidArgument, "image.mask_bits selects bits of a mask plane: set image.mask_hdu too");
  }
  if (!image.weight_hdu().empty()) {  // a variance plane: its median over unmasked pixels is the noise variance
    m.variance_path = in.path;
    m.variance_hdu = io::HduSelector::parse(image.weight_hdu());
    m.variance_sha256 = in.sha256;
  }
}

}  // namespace

void confine_settings_paths(config::Settings& s, const config::Settings& defaults, const PathPolicy& paths) {
  std::string& file = s.observation.psf.file;
  if (file.empty() || file == defaults.observation.psf.file) return;
  try {
    file = paths.input(file).string();
  } catch (const core::Error& e) {
    fail(e.code(), std::string("estimator setting observation.psf.file: ") + e.what() +
                       " (it names a file on the server; to send a PSF image of yours, give it as psf.image: "
                       "anacal-cli measure --psf FILE)");
  }
}

InputResolver server_path_resolver(const ServiceEnv& env, std::string no_root_hint) {
  return [&env, hint = std::move(no_root_hint)](const v1::ImageSource& source, const std::string& field) {
    MeasureInput in;
    if (source.source_case() == v1::ImageSource::kServerPath) {
      if (!env.paths.enabled())
        fail(ErrorCode::kPermissionDenied, field + ".server_path " + source.server_path() +
                                               ": this server allows no server paths (no --allowed-root)" + hint);
      in.path = env.paths.input(source.server_path()).string();
      in.display_name = in.path;
    } else if (source.source_case() == v1::ImageSource::kUploadId) {
      fail(ErrorCode::kUnimplemented, field + ": uploads are not accepted here; give a server_path");
    } else {
      fail(ErrorCode::kInvalidArgument, field + ": give server_path or upload_id");
    }
    return in;
  };
}

PreparedMeasure prepare_measure(const v1::MeasureImageRequest& request, const ServiceEnv& env,
                                const InputResolver& resolve) {
  PreparedMeasure p;
  pipeline::MeasureRequest& req = p.request;
  auto input = [&](const v1::ImageSource& source, const std::string& field) {
    if (field != "image" && (!source.weight_hdu().empty() || !source.mask_hdu().empty()))
      fail(ErrorCode::kInvalidArgument, field + ": weight_hdu and mask_hdu are planes of the image's file; set them on image");
    if (field != "image" && field != "mask" && source.mask_bits() != 0)
      fail(ErrorCode::kInvalidArgument, field + ": mask_bits applies to image (with mask_hdu) or mask only");
    MeasureInput in = resolve(source, field);
    p.inputs.push_back(in);
    return in;
  };

  // ---- the image
  p.image = input(request.image(), "image");
  req.image_path = p.image.path;
  req.image_sha256 = p.image.sha256;
  req.hdu = io::HduSelector::parse(request.image().hdu());

  // ---- settings, then the typed PSF of the request (never through settings text)
  req.settings = proto_convert::layered_settings(env.default_settings, request.estimator());
  confine_settings_paths(req.settings, env.default_settings, env.paths);
  config::PsfSettings& psf = req.settings.observation.psf;
  const v1::PsfSpec& spec = request.psf();
  switch (spec.model()) {
    case v1::PSF_MODEL_UNSPECIFIED: break;
    case v1::PSF_MODEL_MOFFAT:
    case v1::PSF_MODEL_GAUSSIAN:
      psf.model = spec.model() == v1::PSF_MODEL_MOFFAT ? "moffat" : "gaussian";
      if (spec.fwhm() != 0) psf.fwhm = spec.fwhm();
      if (spec.beta() != 0) psf.beta = spec.beta();
      break;
    case v1::PSF_MODEL_IMAGE: {
      const MeasureInput in = input(spec.image(), "psf.image");
      psf.model = "image";
      psf.file = in.path;
      if (!spec.image().hdu().empty()) psf.hdu = spec.image().hdu();
      break;
    }
    default: fail(ErrorCode::kInvalidArgument, "psf.model: unknown value " + std::to_string(spec.model()));
  }
  try {
    config::validate(req.settings);
  } catch (const core::Error& e) {
    fail(e.code(), std::string("psf: ") + e.what());
  }

  // ---- the PSF grid: its cube through input() as every file; the layout arrives typed
  if (request.has_psf_grid()) {
    const v1::PsfGrid& g = request.psf_grid();
    if (!g.cube().hdu().empty())
      fail(ErrorCode::kInvalidArgument, "psf_grid.cube.hdu: not supported (the cube is the file's 3-D image)");
    if (g.layout_file_name().size() > 4096)
      fail(ErrorCode::kInvalidArgument, "psf_grid.layout_file_name: longer than 4096 bytes");
    const std::string& sha = g.layout_sha256();
    if (!sha.empty() && (sha.size() != 64 || sha.find_first_not_of("0123456789abcdef") != std::string::npos))
      fail(ErrorCode::kInvalidArgument, "psf_grid.layout_sha256: must be 64 lowercase hex digits (or empty)");
    if (g.cube().source_case() == v1::ImageSource::SOURCE_NOT_SET)
      fail(ErrorCode::kInvalidArgument, "psf_grid.cube: give server_path or upload_id");
    pipeline::MeasureRequest::TypedPsfGrid& t = req.psf_grid_typed;
    t.layout.n_cells_x = g.x_edges_size() - 1;
    t.layout.n_cells_y = g.y_edges_size() - 1;
    t.layout.x_edges.assign(g.x_edges().begin(), g.x_edges().end());
    t.layout.y_edges.assign(g.y_edges().begin(), g.y_edges().end());
    t.origin.name = g.layout_file_name().empty() ? "anacal.v1.PsfGrid" : g.layout_file_name();
    t.origin.sha256 = sha;
    try {
      psf::validate(t.layout);  // before the cube is opened, with the messages of --psf-grid
    } catch (const core::Error& e) {
      fail(e.code(), "PSF grid " + t.origin.name + ": " + e.what());
    }
    p.psf_grid_cube = input(g.cube(), "psf_grid.cube");
    t.cube_path = p.psf_grid_cube.path;
    t.cube_sha256 = p.psf_grid_cube.sha256;
  }

  // ---- masking: planes of the image's file, or files of their own (before the noise image,
  // which stays the last of p.inputs)
  add_image_planes(request.image(), p.image, req.masking);
  if (!req.masking.mask_path.empty()) p.mask = p.image;
  if (!req.masking.variance_path.empty()) p.variance = p.image;
  if (request.has_mask()) {
    if (!p.mask.path.empty()) fail(ErrorCode::kInvalidArgument, "give image.mask_hdu or mask, not both");
    p.mask = input(request.mask(), "mask");
    req.masking.mask_path = p.mask.path;
    req.masking.mask_hdu = io::HduSelector::parse(request.mask().hdu());
    req.masking.mask_sha256 = p.mask.sha256;
    if (request.mask().mask_bits() != 0) req.masking.mask_bits = std::to_string(request.mask().mask_bits());
  }
  if (request.has_variance()) {
    if (!p.variance.path.empty()) fail(ErrorCode::kInvalidArgument, "give image.weight_hdu or variance, not both");
    p.variance = input(request.variance(), "variance");
    req.masking.variance_path = p.variance.path;
    req.masking.variance_hdu = io::HduSelector::parse(request.variance().hdu());
    req.masking.variance_sha256 = p.variance.sha256;
  }
  if (request.has_star_catalog()) {
    p.star_catalog = input(request.star_catalog(), "star_catalog");
    req.masking.star_catalog_path = p.star_catalog.path;
    req.masking.star_catalog_sha256 = p.star_catalog.sha256;
  }

  // ---- renoising
  switch (request.renoise()) {
    case v1::RENOISE_MODE_UNSPECIFIED:
    case v1::RENOISE_MODE_SEED:
      req.renoise = pipeline::RenoiseMode::kSeed;
      req.noise_seed = request.noise_seed();
      break;
    case v1::RENOISE_MODE_NONE: req.renoise = pipeline::RenoiseMode::kNone; break;
    case v1::RENOISE_MODE_NOISE_IMAGE: {
      const MeasureInput n = input(request.noise(), "noise");
      req.renoise = pipeline::RenoiseMode::kNoiseImage;
      req.noise_image_path = n.path;
      req.noise_image_sha256 = n.sha256;
      break;
    }
    default: fail(ErrorCode::kInvalidArgument, "renoise: unknown value " + std::to_string(request.renoise()));
  }
  if (request.noise().source_case() != v1::ImageSource::SOURCE_NOT_SET &&
      request.renoise() != v1::RENOISE_MODE_NOISE_IMAGE)
    fail(ErrorCode::kInvalidArgument, "noise is given but renoise is not RENOISE_MODE_NOISE_IMAGE");

  // ---- world coordinates
  req.wcs.ignore = request.wcs().ignore_wcs();
  switch (request.wcs().shear_frame()) {
    case v1::SHEAR_FRAME_UNSPECIFIED:
    case v1::SHEAR_FRAME_PIXEL: req.wcs.shear_frame = pipeline::ShearFrame::kPixel; break;
    case v1::SHEAR_FRAME_SKY: req.wcs.shear_frame = pipeline::ShearFrame::kSky; break;
    default: fail(ErrorCode::kInvalidArgument, "wcs.shear_frame: unknown value " + std::to_string(request.wcs().shear_frame()));
  }

  // ---- limits and output
  req.max_pixels = env.limits.max_pixels;
  if (request.threads() < 0) fail(ErrorCode::kInvalidArgument, "threads must be >= 0");
  req.threads = request.threads();
  const v1::OutputOptions& output = request.output();
  if (output.batch_bytes() < 0) fail(ErrorCode::kInvalidArgument, "output.batch_bytes must be >= 0");
  const v1::OutputFormat format = output.format();
  if (format != v1::OUTPUT_FORMAT_UNSPECIFIED && format != v1::OUTPUT_FORMAT_COLUMNS && format != v1::OUTPUT_FORMAT_FITS &&
      format != v1::OUTPUT_FORMAT_ECSV)
    fail(ErrorCode::kInvalidArgument, "output.format: unknown value " + std::to_string(format));
  if (!output.server_output_path().empty()) {
    if (!env.paths.enabled())
      fail(ErrorCode::kPermissionDenied, "output.server_output_path: this server allows no server paths (no --allowed-root)");
    p.server_output = env.paths.output(output.server_output_path()).string();
    // In the order of the CLI's local checks: an input named as the output first, then the output
    // path itself (directory, name, "exists" unless overwrite) by io's one check and message.
    std::vector<std::string> read;
    for (const auto& in : p.inputs) read.push_back(in.path);
    if (!req.settings.observation.psf.file.empty() && req.settings.observation.psf.model == "image")
      read.push_back(req.settings.observation.psf.file);
    io::check_output_not_input(p.server_output, read);
    io::check_output_path(p.server_output, output.overwrite());
  }
  p.ecsv = format == v1::OUTPUT_FORMAT_ECSV || (format != v1::OUTPUT_FORMAT_FITS && p.server_output.ends_with(".ecsv"));
  return p;
}

// The requested subset of columns (a copy only when a subset is asked for).
const io::Table& select_columns(const io::Table& table, const google::protobuf::RepeatedPtrField<std::string>& names,
                                io::Table& out) {
  if (names.empty()) return table;
  for (const auto& name : names) {
    const io::Column* c = table.find(name);
    if (!c) {
      std::string known;
      for (const auto& k : table.columns()) known += (known.empty() ? "" : ", ") + k.name;
      fail(ErrorCode::kInvalidArgument, "output.columns: no column '" + name + "' (known: " + known + ")");
    }
    out.add(c->name, c->data, c->unit, c->description);
  }
  out.header() = table.header();
  return out;
}

void write_catalogue(const std::string& path, const io::Table& table, bool ecsv, bool overwrite) {
  if (ecsv) {
    io::write_ecsv(path, table, overwrite);
  } else {
    io::TableWriteOptions wo;
    wo.overwrite = overwrite;
    io::write_fits_table(path, table, wo);
  }
}

void fill_measure_summary(const pipeline::MeasureOutcome& out, const pipeline::MeasureRequest& req,
                          v1::MeasureSummary& s, const SummaryTextScrub& scrub) {
  const auto text = [&scrub](const std::string& t) { return scrub ? scrub(t) : t; };
  s.set_nx(out.nx);
  s.set_ny(out.ny);
  s.set_detections(static_cast<std::int64_t>(out.process.detections));
  s.set_w_positive(static_cast<std::int64_t>(out.process.w_positive));
  s.set_g1(out.shear.g1);
  s.set_g2(out.shear.g2);
  s.set_sum_w(out.shear.sum_w);
  s.set_sum_we1(out.shear.sum_we1);
  s.set_sum_we2(out.shear.sum_we2);
  s.set_sum_r11(out.shear.sum_r11);
  s.set_sum_r22(out.shear.sum_r22);
  s.set_sigma0(out.estimator.sigmas.sigma0);
  s.set_pixel_scale(out.observation.pixel_scale);
  s.set_pixel_scale_source(out.observation.pixel_scale_source);
  s.set_noise_variance(out.observation.noise_variance);
  s.set_noise_variance_source(out.observation.noise_variance_source);
  s.set_renoising(fpfs::to_string(out.process.renoising));
  s.set_psf_description(text(out.psf_description));
  s.set_settings_sha256(config::settings_sha256(req.settings));
  s.set_threads(out.process.threads);
  auto* t = s.mutable_timings();
  t->set_read_s(out.read_seconds);
  t->set_setup_s(out.setup_seconds);
  t->set_compute_s(out.process.total_seconds);
  for (const auto& w : out.warnings) s.add_warnings(text(w));
}

}  // namespace anacal::server
