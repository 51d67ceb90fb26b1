// `anacal-cli simulate ...`: image simulations. This file creates the `simulate` command and its
// `catalog` subcommand (render a user catalogue of galaxies with GalSim's recipe, core/render);
// the field simulations `cluster` and `constant-shear` are sibling subcommands
// (cmd_simulate_field.cpp).
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/input_file.h"
#include "anacal/core/sha256.h"
#include "anacal/io/atomic_file.h"
#include "anacal/io/fits_image.h"
#include "anacal/pipeline/simulate.h"
#include "anacal/wcs/wcs.h"
#include "anacal/psf/moffat.h"
#include "anacal/render/catalog.h"
#include "anacal/render/devaucouleurs_ft.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/noise.h"
#include "commands.h"
#include "settings_options.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;

struct CatalogOptions {
  bool local = false;
  std::string catalog;
  int nx = 0, ny = 0;
  double psf_fwhm = 0.8, psf_beta = 2.5;
  std::string psf_file;
  double pixel_scale = 0.2;
  std::string method = "auto";
  std::string stamp = "auto";
  bool no_noise = false;
  double noise_sigma = sim::kLsstIBandNoiseSigma;
  std::uint64_t seed = 0;
  std::string dtype = "float32";
  std::string output;
  bool overwrite = false;
  int threads = 0;
  std::string center_radec;  // empty = pipeline::kDefaultSimulationRa/Dec
};

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

void run_catalog(const CatalogOptions& o, const GlobalOptions& global) {
  if (!o.local) {
    core::fail(ErrorCode::kUnavailable, "simulating through anacald is not available in this build yet; run with --local");
  }
  // Before any work: inputs are regular files (a FIFO would block the read), and the image must
  // not replace its own catalogue or PSF file.
  (void)core::InputFile(o.catalog, "catalogue");
  if (!o.psf_file.empty()) (void)core::InputFile(o.psf_file, "PSF");
  io::check_output_not_input(o.output, {o.catalog, o.psf_file});
  std::error_code ec;  // a bad name (too long) is check_output_path's to report, with its code
  if (!o.overwrite && std::filesystem::exists(o.output, ec)) {
    core::fail(ErrorCode::kAlreadyExists, o.output + ": exists (use --overwrite to replace it)");
  }
  io::check_output_path(o.output, o.overwrite);
  if (static_cast<std::int64_t>(o.nx) * o.ny > io::kDefaultMaxPixels) {
    core::fail(ErrorCode::kResourceExhausted, "--nx x --ny = " + std::to_string(static_cast<std::int64_t>(o.nx) * o.ny) +
                                                  " pixels exceeds the limit of " + std::to_string(io::kDefaultMaxPixels));
  }
  const auto start = std::chrono::steady_clock::now();
  const render::GalaxyCatalog cat = render::read_galaxy_catalog(o.catalog);
  if (!cat.ignored_columns.empty()) note(global, o.catalog + ": ignoring columns " + join(cat.ignored_columns));

  render::RenderSettings rs;
  rs.pixel_scale = o.pixel_scale;
  rs.method = o.method == "no_pixel" ? psf::DrawMethod::kNoPixel : psf::DrawMethod::kAuto;
  std::unique_ptr<render::Renderer> renderer;
  io::Header h;
  if (o.psf_file.empty()) {
    auto psf = std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(o.psf_beta, o.psf_fwhm));
    h.set("PSFMODEL", "moffat", "untruncated Moffat, analytic (GalSim-exact rendering)");
    h.set("PSFFWHM", psf->fwhm(), "[arcsec] PSF FWHM");
    h.set("PSFBETA", psf->beta(), "Moffat beta");
    h.set("PSFRD", psf->scale_radius(), "[arcsec] Moffat scale radius");
    renderer = std::make_unique<render::Renderer>(psf, rs);
  } else {
    if (o.method == "no_pixel") {
      core::fail(ErrorCode::kInvalidArgument, "--method no_pixel needs an analytic PSF: a PSF image (" + o.psf_file +
                                                  ") already contains the pixel response");
    }
    const io::FitsImage psf_image = io::read_image(o.psf_file);
    renderer = std::make_unique<render::Renderer>(render::Renderer::with_psf_image(psf_image.pixels, rs));
    h.set("PSFMODEL", "image", "PSF image x galaxy in k (DFT), approximation: not GalSim's InterpolatedImage");
    h.set("PSFFILE", o.psf_file, "PSF image (pixel response included, centre at nx/2, ny/2)");
    h.set("PSFSHA", core::sha256_file_hex(o.psf_file), "SHA-256 of the PSF file");
    h.set("PSFSIZE", psf_image.pixels.nx(), "PSF image side (padded to even, normalised to sum 1)");
  }

  core::ImageD field(o.nx, o.ny);
  const render::StampMode mode = o.stamp == "full" ? render::StampMode::kFull : render::StampMode::kAuto;
  const render::CatalogRenderStats stats = render::render_catalog(cat.galaxies, *renderer, mode, field, o.threads);
  const auto rendered = std::chrono::steady_clock::now();
  const bool noise = !o.no_noise && o.noise_sigma > 0;
  if (noise) {
    sim::NoiseSpec spec;
    spec.sigma = o.noise_sigma;
    spec.seed = o.seed;
    sim::add_white_noise(field, spec, o.threads);
  }

  const psf::GSParams& g = renderer->gsparams();
  h.set("SIMKIND", "catalog", "galaxies of a user catalogue (anacal-cli simulate catalog)");
  h.set("CATALOG", o.catalog, "input catalogue");
  h.set("CATSHA", core::sha256_file_hex(o.catalog), "SHA-256 of the catalogue file");
  h.set("CATFMT", cat.format, "catalogue format");
  h.set("NGAL", static_cast<std::int64_t>(cat.galaxies.size()), "catalogue rows rendered");
  h.set("NUNDRAWN", static_cast<std::int64_t>(cat.skipped_undrawn), "rows skipped for drawn = 0 (truth catalogues)");
  h.set("NDRAWN", static_cast<std::int64_t>(stats.drawn), "galaxies drawn (light reaches the image)");
  h.set("NOUTSIDE", static_cast<std::int64_t>(stats.outside), "auto stamps entirely outside the image");
  h.set("NNOFLUX", static_cast<std::int64_t>(stats.no_flux), "rows with every flux 0");
  h.set("PIXSCALE", o.pixel_scale, "[arcsec/pixel] pixel scale");
  {
    const wcs::SkyPosition centre = o.center_radec.empty()
                                        ? wcs::SkyPosition{pipeline::kDefaultSimulationRa, pipeline::kDefaultSimulationDec}
                                        : wcs::parse_radec(o.center_radec, "--center-radec");
    pipeline::add_tan_wcs(h, o.nx, o.ny, o.pixel_scale, centre.ra, centre.dec);
  }
  h.set("METHOD", o.method, "GalSim drawImage method: auto (with the pixel) or no_pixel");
  h.set("STAMP", o.stamp, "auto: GalSim's automatic stamp per galaxy; full: each over the whole image");
  h.set("RENDERER", "GalSim 2.8.4 drawImage FFT recipe (core/render)", "rendering");
  h.set("GALMODEL", "exp disk + deV bulge + point (Gaussian 1e-4\")", "components, each sheared by its e");
  h.set("ORDER", "shapes, sum, lens, PSF, pixel", "order of operations per galaxy");
  h.set("ECONV", "e = reduced shear (a-b)/(a+b), shear(g1=e1, g2=e2)", "intrinsic shape convention");
  h.set("LENSCONV", "J = sqrt(mu) S(g), flux x mu", "lensing: GalSim lens(g1, g2, mu)");
  h.set("POSCONV", "x, y: 0-based pixel of the lensed centroid", "catalogue positions");
  h.set("HLRCONV", "half-light radius in arcsec, before shape and lensing", "catalogue sizes");
  h.set("DEVTABLE", "contour Hankel, spline in ln k, rel err < 1e-8", "de Vaucouleurs FT");
  h.set("DEVKMAX", render::devaucouleurs::table_info().kappa_max, "[1/hlr] table end, k^-9/4 beyond");
  h.set("GSFOLD", g.folding_threshold, "GSParams folding_threshold");
  h.set("GSMAXK", g.maxk_threshold, "GSParams maxk_threshold");
  h.set("GSKACC", g.kvalue_accuracy, "GSParams kvalue_accuracy");
  h.set("GSXACC", g.xvalue_accuracy, "GSParams xvalue_accuracy");
  h.set("GSSTEPKH", g.stepk_minimum_hlr, "GSParams stepk_minimum_hlr");
  h.set("GSMINFFT", g.minimum_fft_size, "GSParams minimum_fft_size");
  h.set("GSMAXFFT", g.maximum_fft_size, "GSParams maximum_fft_size");
  h.set("NOISE", noise, "white Gaussian noise added");
  h.set("NOISESIG", noise ? o.noise_sigma : 0.0, "noise sigma per pixel");
  h.set("SEED", static_cast<std::int64_t>(o.seed), "noise seed");
  h.set("NOISERNG", "sim::add_white_noise, rotation 0, field 0", "CounterRng(stream_key(seed,0),0).normal_pair");
  h.set("DTYPE", o.dtype, "stored pixel type (rendered in double)");
  io::ImageWriteOptions w;
  w.pixel_type = o.dtype == "float64" ? io::PixelType::kFloat64 : io::PixelType::kFloat32;
  w.overwrite = o.overwrite;
  io::write_image(o.output, field, h, w);

  const double seconds = std::chrono::duration<double>(rendered - start).count();
  std::ostringstream msg;
  msg << o.output << ": " << o.nx << "x" << o.ny << ", " << stats.drawn << " of " << cat.galaxies.size()
      << " galaxies drawn (" << stats.outside << " outside, " << stats.no_flux << " without flux), "
      << renderer->psf_description() << ", " << o.method << ", stamps " << o.stamp << ", "
      << (noise ? "noise sigma " + std::to_string(o.noise_sigma) : std::string("no noise")) << ", read+render "
      << seconds << " s";
  note(global, msg.str());
}

void register_catalog(CLI::App& simulate, const GlobalOptions& global) {
  auto o = std::make_shared<CatalogOptions>();
  CLI::App* cmd = simulate.add_subcommand("catalog", "Render the galaxies of a catalogue (CSV or FITS table)");
  cmd->add_flag("--local", o->local, "Run in this process (no anacald)");
  cmd->add_option("--catalog", o->catalog,
                  "Galaxies: x, y (0-based pixels) and optional flux_disk, hlr_disk, e1_disk, e2_disk, flux_bulge, "
                  "hlr_bulge, e1_bulge, e2_bulge, flux_point, g1, g2, mu")
      ->required();
  // Numbers follow the CLI's one rule (number_rule: finite, not subnormal, in range; exit 3).
  using config::NumberRule;
  cmd->add_option("--nx", o->nx, "Image width in pixels")->required()->check(number_rule("--nx", 1, 100000));
  cmd->add_option("--ny", o->ny, "Image height in pixels")->required()->check(number_rule("--ny", 1, 100000));
  auto* fwhm = cmd->add_option("--psf-fwhm", o->psf_fwhm, "Moffat PSF FWHM in arcsec (default 0.8)")
                   ->check(number_rule("--psf-fwhm", NumberRule::kPositive));
  auto* beta = cmd->add_option("--psf-beta", o->psf_beta, "Moffat PSF beta (default 2.5)")
                   ->check(number_rule("--psf-beta", NumberRule::kFinite));
  cmd->add_option("--psf", o->psf_file, "PSF image (FITS) instead of the Moffat; includes the pixel response")
      ->excludes(fwhm)
      ->excludes(beta);
  cmd->add_option("--pixel-scale", o->pixel_scale, "arcsec/pixel (default 0.2)")->check(number_rule("--pixel-scale", NumberRule::kPositive));
  cmd->add_option("--method", o->method, "auto (with the pixel response) or no_pixel")
      ->check(CLI::IsMember({"auto", "no_pixel"}));
  cmd->add_option("--stamp", o->stamp, "auto (GalSim's stamp size per galaxy) or full (each galaxy over the whole image: one image-sized FFT per galaxy)")
      ->check(CLI::IsMember({"auto", "full"}));
  auto* sigma = cmd->add_option("--noise-sigma", o->noise_sigma, "Pixel noise sigma (default LSST i band, 0.59574)")
                    ->check(number_rule("--noise-sigma", NumberRule::kNonNegative));
  cmd->add_flag("--no-noise", o->no_noise, "Noiseless image")->excludes(sigma);
  cmd->add_option("--seed", o->seed, "Noise seed (default 0)");
  cmd->add_option("--center-radec", o->center_radec,
                  "RA,DEC (deg, ICRS) of the image centre in the image's TAN WCS (north up, east left; default 150.1,2.2)");
  cmd->add_option("--dtype", o->dtype, "float32 (default) or float64 pixels")->check(CLI::IsMember({"float32", "float64"}));
  cmd->add_option("--threads", o->threads, "Worker threads (0 = the CPUs this process may use)")->check(number_rule("--threads", 0, 1024));
  cmd->add_option("-o,--output", o->output, "Image FITS file")->required();
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing output");
  cmd->callback([o, &global] { run_catalog(*o, global); });
}

}  // namespace

void register_simulate(CLI::App& app, const GlobalOptions& global) {
  CLI::App* simulate = app.add_subcommand("simulate", "Image simulations (GalSim-accurate rendering)");
  simulate->require_subcommand(1);
  register_catalog(*simulate, global);
}

}  // namespace anacal::cli
