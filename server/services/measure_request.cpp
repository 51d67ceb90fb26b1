#include "measure_request.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/io/atomic_file.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using core::fail;

std::string num(double v) {
  if (std::isnan(v)) return "none";
  return core::format_significant(v, 17);
}

bool yaml_sets_preset(const std::string& text) {
  try {
    const YAML::Node node = YAML::Load(text);
    return node.IsMap() && node["preset"];
  } catch (const YAML::Exception&) {
    return false;  // ConfigBuilder reports the syntax error with its origin
  }
}

bool override_sets_preset(const std::string& assignment) {
  std::string key = assignment.substr(0, assignment.find('='));
  while (!key.empty() && key.back() == ' ') key.pop_back();
  while (!key.empty() && key.front() == ' ') key.erase(key.begin());
  return key == "preset";
}

// The dump of `s` without the preset and the fpfs block, for requests that choose a preset.
std::string dump_without_fpfs(const config::Settings& s) {
  std::istringstream in(config::dump_yaml(s, /*with_comments=*/false));
  std::string out;
  bool skipping = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("preset:", 0) == 0) continue;
    if (line.rfind("fpfs:", 0) == 0) {
      skipping = true;
      continue;
    }
    if (skipping && (line.empty() || line[0] == ' ')) continue;
    skipping = false;
    out += line + "\n";
  }
  return out;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

config::Settings layered_settings(const config::Settings& defaults, const v1::EstimatorConfig& e) {
  std::vector<std::string> typed;
  auto add = [&](const char* key, const std::string& value) { typed.push_back(std::string(key) + "=" + value); };
  if (e.preset() == v1::ESTIMATOR_PRESET_ANACAL_071) add("preset", "anacal071");
  if (e.preset() == v1::ESTIMATOR_PRESET_PAPER_TABLE1) add("preset", "paper_table1");
  if (e.has_npix()) add("fpfs.npix", std::to_string(e.npix()));
  if (e.has_sigma_shapelets()) add("fpfs.sigma_shapelets", num(e.sigma_shapelets()));
  if (e.has_kmax_thres()) add("fpfs.kmax_thres", num(e.kmax_thres()));
  if (e.has_bound()) add("fpfs.bound", std::to_string(e.bound()));
  if (e.has_fthres()) add("fpfs.fthres", num(e.fthres()));
  if (e.has_pthres()) add("fpfs.pthres", num(e.pthres()));
  if (e.has_snr_min()) add("fpfs.snr_min", num(e.snr_min()));
  if (e.has_r2_min()) add("fpfs.r2_min", num(e.r2_min()));
  if (e.has_omega_r2()) add("fpfs.omega_r2", num(e.omega_r2()));
  if (e.has_v_min()) add("fpfs.v_min", num(e.v_min()));
  if (e.has_omega_v()) add("fpfs.omega_v", num(e.omega_v()));
  if (e.has_c0()) add("fpfs.c0", num(e.c0()));
  if (e.has_m00_max()) add("fpfs.m00_max", std::isnan(e.m00_max()) || e.m00_max() < 0 ? "none" : num(e.m00_max()));
  if (e.has_mag_zero()) add("observation.mag_zero", num(e.mag_zero()));
  if (e.has_noise_variance()) add("observation.noise_variance", num(e.noise_variance()));
  if (e.has_pixel_scale()) add("observation.pixel_scale", num(e.pixel_scale()));

  bool preset = e.preset() != v1::ESTIMATOR_PRESET_UNSPECIFIED;
  for (const auto& y : e.yaml()) preset = preset || yaml_sets_preset(y);
  for (const auto& o : e.overrides()) preset = preset || override_sets_preset(o);

  config::ConfigBuilder builder;
  builder.add_yaml_text(preset ? dump_without_fpfs(defaults) : config::dump_yaml(defaults, false), "server defaults");
  for (int i = 0; i < e.yaml_size(); ++i) builder.add_yaml_text(e.yaml(i), "estimator.yaml[" + std::to_string(i) + "]");
  for (const auto& o : e.overrides()) builder.add_override(o);
  for (const auto& o : typed) builder.add_override(o);
  return builder.build();
}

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
    if (!source.weight_hdu().empty() || !source.mask_hdu().empty())
      fail(ErrorCode::kUnimplemented, field + ": weight_hdu and mask_hdu are not implemented in v1");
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
  req.settings = layered_settings(env.default_settings, request.estimator());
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
  p.ecsv = format == v1::OUTPUT_FORMAT_ECSV || (format != v1::OUTPUT_FORMAT_FITS && ends_with(p.server_output, ".ecsv"));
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
