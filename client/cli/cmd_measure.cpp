// `anacal-cli measure IMAGE.fits --local ...`: detect and measure with the FPFS estimator and write
// the catalogue (AnaCal's columns) beside the image. The work is core/pipeline's measure_image, the
// same function the server runs, so local and remote results are identical.
#include <cstdio>
#include <iostream>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/io/table.h"
#include "anacal/pipeline/measure.h"
#include "commands.h"
#include "settings_options.h"

namespace anacal::cli {
namespace {

struct MeasureOptions {
  SettingsOptions settings;
  std::string image;
  bool local = false;
  std::string psf_file;
  double psf_fwhm = 0, psf_beta = 0;
  double noise_variance = 0;
  std::string noise_image;
  std::int64_t noise_seed = -1;
  bool no_renoise = false;
  double pixel_scale = 0;
  double mag_zero = 0;
  bool mag_zero_given = false;
  std::string hdu;
  std::string output;
  std::string format = "auto";
  bool overwrite = false;
  int threads = 0;
};

void run_measure(const MeasureOptions& o, const GlobalOptions& global) {
  if (!o.local)
    core::fail(core::ErrorCode::kUnavailable,
               "measuring through anacald is not available in this build yet; run with --local");
  SettingsOptions layered = o.settings;
  // Dedicated options are --set overrides applied last, so they win over --config files and --set.
  auto add = [&](const std::string& key, const std::string& value) { layered.overrides.push_back(key + "=" + value); };
  auto num = [](double v) {
    std::ostringstream s;
    s.precision(17);
    s << v;
    return s.str();
  };
  if (!o.psf_file.empty()) {
    add("observation.psf.model", "image");
    add("observation.psf.file", "'" + o.psf_file + "'");
  } else if (o.psf_fwhm != 0 || o.psf_beta != 0) {
    add("observation.psf.model", "moffat");
    if (o.psf_fwhm != 0) add("observation.psf.fwhm", num(o.psf_fwhm));
    if (o.psf_beta != 0) add("observation.psf.beta", num(o.psf_beta));
  }
  if (o.noise_variance != 0) add("observation.noise_variance", num(o.noise_variance));
  if (o.pixel_scale != 0) add("observation.pixel_scale", num(o.pixel_scale));
  if (o.mag_zero_given) add("observation.mag_zero", num(o.mag_zero));

  pipeline::MeasureRequest req;
  req.image_path = o.image;
  req.hdu = io::HduSelector::parse(o.hdu);
  req.settings = layered.build();
  req.threads = o.threads;
  if (!o.noise_image.empty()) {
    req.renoise = pipeline::RenoiseMode::kNoiseImage;
    req.noise_image_path = o.noise_image;
  } else if (o.no_renoise) {
    req.renoise = pipeline::RenoiseMode::kNone;
  } else {
    req.renoise = pipeline::RenoiseMode::kSeed;
    req.noise_seed = o.noise_seed >= 0 ? static_cast<std::uint64_t>(o.noise_seed) : 0;
    if (o.noise_seed < 0)
      note(global, "renoising with a generated noise image (seed 0); give --noise-image, --noise-seed or --no-renoise");
  }
  if (req.settings.observation.psf.model != "image" && o.psf_fwhm == 0 && o.psf_beta == 0)
    note(global, "PSF: the configured model (" + req.settings.observation.psf.model +
                     " fwhm=" + num(req.settings.observation.psf.fwhm) + "); give --psf or --psf-fwhm/--psf-beta for your data");

  std::string format = o.format;
  std::string output = o.output;
  if (format == "auto") format = output.size() > 5 && output.substr(output.size() - 5) == ".ecsv" ? "ecsv" : "fits";
  if (output == "-" && format == "auto") format = "ecsv";
  if (output.empty()) output = pipeline::default_catalogue_path(o.image, format == "ecsv" ? ".ecsv" : ".fits");
  if (output == "-" && format != "ecsv")
    core::fail(core::ErrorCode::kInvalidArgument, "-o - writes to stdout, which needs --format ecsv");

  const pipeline::MeasureOutcome out = pipeline::measure_image(req);
  for (const auto& w : out.warnings) note(global, "warning: " + w);
  if (format == "ecsv") {
    io::write_ecsv(output, out.catalogue, o.overwrite);
  } else {
    io::TableWriteOptions wo;
    wo.overwrite = o.overwrite;
    io::write_fits_table(output, out.catalogue, wo);
  }
  std::ostringstream msg;
  msg.precision(4);
  msg << o.image << ": " << out.nx << "x" << out.ny << ", " << out.process.detections << " detections, "
      << out.process.w_positive << " with w > 0, g1 = " << out.shear.g1 << ", g2 = " << out.shear.g2 << ", sigma0 = "
      << out.estimator.sigmas.sigma0 << ", renoise " << fpfs::to_string(out.process.renoising) << ", "
      << out.process.threads << " threads, " << out.total_seconds << " s -> " << output;
  note(global, msg.str());
  if (global.verbose) {
    std::ostringstream t;
    t.precision(3);
    t << "timings: read + checksums " << out.read_seconds << " s, PSF + estimator set-up " << out.setup_seconds
      << " s, noise " << out.process.noise_seconds << " s, detection " << out.process.detection_seconds
      << " s, measurement " << out.process.measurement_seconds << " s, total " << out.total_seconds << " s";
    note(global, t.str());
  }
}

}  // namespace

void register_measure(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<MeasureOptions>();
  CLI::App* cmd = app.add_subcommand("measure", "Detect and measure galaxy shapes with FPFS (AnaCal 0.7.1)");
  cmd->add_option("image", o->image, "FITS image")->required();
  cmd->add_flag("--local", o->local, "Run the core in this process (no anacald)");
  auto* psf = cmd->add_option("--psf", o->psf_file, "PSF image (FITS); centred, cropped/padded to npix, sum 1");
  cmd->add_option("--psf-fwhm", o->psf_fwhm, "Moffat PSF FWHM in arcsec")->excludes(psf);
  cmd->add_option("--psf-beta", o->psf_beta, "Moffat PSF beta")->excludes(psf);
  cmd->add_option("--noise-variance", o->noise_variance,
                  "Per-pixel noise variance (default: header NOISEVAR/VARIANCE, else estimated)");
  auto* ni = cmd->add_option("--noise-image", o->noise_image, "Pure-noise image for renoising (same shape)");
  auto* ns = cmd->add_option("--noise-seed", o->noise_seed, "Renoise with a generated noise image from this seed")
                 ->check(CLI::NonNegativeNumber)
                 ->excludes(ni);
  cmd->add_flag("--no-renoise", o->no_renoise, "No renoising (no noise-bias correction)")->excludes(ni)->excludes(ns);
  cmd->add_option("--pixel-scale", o->pixel_scale, "Pixel scale in arcsec (default: from the header)");
  cmd->add_option("--mag-zero", o->mag_zero, "Magnitude zero point (default 30)")->each([o](const std::string&) {
    o->mag_zero_given = true;
  });
  cmd->add_option("--hdu", o->hdu, "HDU index (0 = primary) or EXTNAME (default: the first 2-D image)");
  cmd->add_option("-o,--output", o->output, "Catalogue file (default IMAGE_anacal.fits beside the image; - = stdout)");
  cmd->add_option("--format", o->format, "fits, ecsv, or auto (from the output name)")
      ->check(CLI::IsMember({"auto", "fits", "ecsv"}));
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing catalogue");
  cmd->add_option("--threads", o->threads, "Worker threads (0 = the CPUs this process may use)")
      ->check(CLI::Range(0, 1024));
  o->settings.add_to(*cmd);
  cmd->callback([o, &global] { run_measure(*o, global); });
}

}  // namespace anacal::cli
