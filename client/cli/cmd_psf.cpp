// `anacal-cli psf render`: draw a PSF model to a FITS image exactly as GalSim's drawImage does
// ('auto' includes the pixel response; --no-pixel samples the profile at pixel centres).
#include <cmath>
#include <iostream>
#include <sstream>

#include "anacal/config/settings.h"
#include "anacal/core/error.h"
#include "anacal/io/fits_image.h"
#include "anacal/psf/draw.h"
#include "anacal/psf/psf_factory.h"
#include "commands.h"
#include "settings_options.h"

namespace anacal::cli {
namespace {

struct RenderOptions {
  SettingsOptions settings;
  std::string model;  // empty = from the configuration
  double fwhm = 0;    // 0 = from the configuration
  double beta = 0;
  int size = 64;
  double pixel_scale = 0;  // 0 = from the configuration (0.2 if unset there)
  std::vector<double> offset;
  std::string centre = "index";
  bool no_pixel = false;
  bool normalize = false;
  std::string dtype = "float64";
  std::string output;
  bool overwrite = false;
};

void run_render(const RenderOptions& o, const GlobalOptions& global) {
  const config::Settings settings = o.settings.build();
  config::PsfSettings psf = settings.observation.psf;
  if (!o.model.empty()) psf.model = o.model;
  if (o.fwhm != 0) psf.fwhm = o.fwhm;
  if (o.beta != 0) psf.beta = o.beta;
  if (psf.model == "image") core::fail(core::ErrorCode::kInvalidArgument, "psf render needs an analytic model (moffat or gaussian), not 'image'");
  const double scale = o.pixel_scale > 0 ? o.pixel_scale : settings.observation.pixel_scale.value_or(0.2);
  const auto profile = psf::make_profile(psf);

  psf::DrawOptions draw;
  draw.nx = draw.ny = o.size;
  draw.pixel_scale = scale;
  draw.method = o.no_pixel ? psf::DrawMethod::kNoPixel : psf::DrawMethod::kAuto;
  draw.centre = o.centre == "geometric" ? psf::StampCentre::kGeometric : psf::StampCentre::kIndex;
  if (!o.offset.empty()) {
    draw.offset_x = o.offset[0];
    draw.offset_y = o.offset[1];
  }
  core::ImageD image = psf::draw(*profile, draw);
  double sum = 0;
  for (double v : image.values()) sum += v;
  if (o.normalize) {
    for (double& v : image.values()) v /= sum;
  }

  const double base = o.centre == "geometric" ? (o.size - 1) / 2.0 : o.size / 2;
  io::Header header;
  header.set("PSFMODEL", psf.model, "PSF profile");
  header.set("FWHM", psf.fwhm, "[arcsec] PSF FWHM");
  if (psf.model == "moffat") header.set("BETA", psf.beta, "Moffat beta (untruncated)");
  header.set("PIXSCALE", scale, "[arcsec/pixel] pixel scale");
  header.set("METHOD", o.no_pixel ? "no_pixel" : "auto", "GalSim drawImage method reproduced");
  header.set("CENTRE", o.centre, "profile centre rule: index = N/2, geometric = (N-1)/2");
  header.set("X0", base + draw.offset_x, "[pix] profile centre x (0-based, centres on integers)");
  header.set("Y0", base + draw.offset_y, "[pix] profile centre y (0-based, centres on integers)");
  header.set("PSFSUM", sum, "sum of the rendered pixels before normalisation");
  header.set("NORMALIZ", o.normalize, "pixels divided by PSFSUM");
  header.set("DESCRIPT", profile->describe(), "profile");
  io::ImageWriteOptions write;
  write.pixel_type = o.dtype == "float32" ? io::PixelType::kFloat32 : io::PixelType::kFloat64;
  write.overwrite = o.overwrite;
  io::write_image(o.output, image, header, write);
  std::ostringstream msg;
  msg << o.output << ": " << profile->describe() << ", " << o.size << "x" << o.size << " @ " << scale
      << "\"/px, " << (o.no_pixel ? "no_pixel" : "auto") << ", centre (" << base + draw.offset_x << ", "
      << base + draw.offset_y << "), sum " << sum;
  note(global, msg.str());
}

}  // namespace

void register_psf(CLI::App& app, const GlobalOptions& global) {
  CLI::App* psf_cmd = app.add_subcommand("psf", "PSF models");
  psf_cmd->require_subcommand(1);
  auto o = std::make_shared<RenderOptions>();
  CLI::App* render = psf_cmd->add_subcommand("render", "Render a PSF model to a FITS image");
  o->settings.add_to(*render);
  render->add_option("--model", o->model, "moffat or gaussian (default: the configuration's)")
      ->check(CLI::IsMember({"moffat", "gaussian"}));
  // Not given = the configuration's value (0 inside); a given 0 is refused by the number rule. The
  // model's own ranges (e.g. of beta) are the core's to check, with a message naming the key.
  render->add_option("--fwhm", o->fwhm, "FWHM in arcsec (default: the configuration's, 0.8)")
      ->check(number_rule("--fwhm", config::NumberRule::kPositive));
  render->add_option("--beta", o->beta, "Moffat beta (default: the configuration's, 2.5)")
      ->check(number_rule("--beta", config::NumberRule::kPositive));
  render->add_option("--size", o->size, "Stamp size N (N x N pixels)")->check(number_rule("--size", 2, 8192));
  render->add_option("--pixel-scale", o->pixel_scale, "Pixel scale in arcsec (default 0.2)")
      ->check(number_rule("--pixel-scale", config::NumberRule::kPositive));
  render->add_option("--offset", o->offset, "Sub-pixel offset DX,DY in pixels")
      ->check(number_rule("--offset", config::NumberRule::kFinite))
      ->delimiter(',')
      ->expected(2)
      ->type_name("DX,DY");
  render->add_option("--centre,--center", o->centre,
                     "index: centre on pixel N/2 (what the measurement expects); geometric: (N-1)/2 as GalSim")
      ->check(CLI::IsMember({"index", "geometric"}));
  render->add_flag("--no-pixel", o->no_pixel, "Without the pixel response (GalSim 'no_pixel')");
  render->add_flag("--normalize", o->normalize, "Divide by the pixel sum (sum 1, as psf.fits for measurement)");
  render->add_option("--dtype", o->dtype, "float32 or float64")->check(CLI::IsMember({"float32", "float64"}));
  render->add_option("-o,--output", o->output, "Output FITS file")->required();
  render->add_flag("--overwrite", o->overwrite, "Replace an existing output file");
  render->callback([o, &global] { run_render(*o, global); });
}

}  // namespace anacal::cli
