// `anacal-cli simulate cluster` and `simulate constant-shear`: a whole field (image, truth
// catalogue, optional renoising noise image and PSF image) from core/pipeline's simulate_field,
// in this process with --local, else on anacald (the same function there).
#include <memory>
#include <string>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/pipeline/simulate.h"
#include "anacal/sim/noise.h"
#include "anacal/wcs/wcs.h"
#include "commands.h"
#include "settings_options.h"
#include "simulate_remote.h"

namespace anacal::cli {
namespace {

// Options every field simulation takes.
struct FieldCommon {
  std::int64_t size = 5000;
  std::uint64_t seed = 0;
  int rotation = 0;
  std::string twin = "scene";
  int shear_sign = 1;
  std::string layout = "random";
  std::string population = "catsim";
  std::string catalog;
  std::string fixed_morphology = "exp";
  double fixed_hlr = 0.5, fixed_mag = 17.0;
  double density = 0;  // 0 = the layout default (238.3 per arcmin^2)
  double spacing = 12.0;
  bool pixel_centres = false;
  double pixel_scale = 0.2;
  double psf_fwhm = 0.8, psf_beta = 2.5;
  double noise_sigma = sim::kLsstIBandNoiseSigma;
  bool no_noise = false;
  std::string noise_image_out, truth_out, psf_out, output;
  std::string dtype = "float32";
  std::string render_fft = "galsim", noise_generator = "polar";
  bool overwrite = false;
  bool local = false;
  int threads = 0;
  std::string center_radec;  // empty = the default (pipeline::kDefaultSimulationRa/Dec)

  void add_to(CLI::App& cmd, std::int64_t default_size) {
    size = default_size;
    // Numbers follow the CLI's one rule (number_rule: finite, not subnormal, in range; exit 3).
    using config::NumberRule;
    cmd.add_option("--size", size, "Image side in pixels")->check(number_rule("--size", 64, 20000));
    cmd.add_option("--seed", seed, "Galaxy seed (a rotated pair shares it; noise is seeded from it and --rotation)");
    cmd.add_option("--rotation", rotation, "0, or 1 for the 90-degree twin")->check(CLI::IsMember({0, 1}));
    cmd.add_option("--twin", twin,
                   "What --rotation 1 turns by 90 degrees: scene (source positions about the halo and shapes; "
                   "keeps each e_T) or shape (each intrinsic shape in place; flips each e_T)")
        ->check(CLI::IsMember({"scene", "shape"}));
    cmd.add_option("--shear-sign", shear_sign,
                   "1, or -1: lens with (kappa, -gamma) at the image positions of +1, with the same noise")
        ->check(CLI::IsMember({1, -1}));
    cmd.add_option("--layout", layout, "random, random_disk, grid or hex")
        ->check(CLI::IsMember({"random", "random_disk", "grid", "hex"}));
    cmd.add_option("--population", population, "catsim (synthetic CatSim stand-in), fixed, or catalog")
        ->check(CLI::IsMember({"catsim", "fixed", "catalog"}));
    cmd.add_option("--catalog", catalog, "CatSim-format FITS table for --population catalog")->check(CLI::ExistingFile);
    cmd.add_option("--fixed-morphology", fixed_morphology, "fixed population: exp, dev or bd (50/50 bulge + disk)")
        ->check(CLI::IsMember({"exp", "dev", "bd"}));
    cmd.add_option("--fixed-hlr", fixed_hlr, "fixed population: half-light radius in arcsec")
        ->check(number_rule("--fixed-hlr", NumberRule::kPositive));
    cmd.add_option("--fixed-mag", fixed_mag, "fixed population: magnitude (zero point 30)")
        ->check(number_rule("--fixed-mag", NumberRule::kFinite));
    cmd.add_option("--density", density, "Sources per arcmin^2 for random layouts (default 238.3)")
        ->check(number_rule("--density", 0.0, 1e5));
    cmd.add_option("--spacing", spacing, "Grid/hex spacing in arcsec")->check(number_rule("--spacing", NumberRule::kPositive));
    cmd.add_flag("--pixel-centres", pixel_centres, "Put every source on a pixel centre");
    cmd.add_option("--pixel-scale", pixel_scale, "arcsec/pixel")->check(number_rule("--pixel-scale", NumberRule::kPositive));
    cmd.add_option("--psf-fwhm", psf_fwhm, "Moffat PSF FWHM in arcsec")->check(number_rule("--psf-fwhm", NumberRule::kPositive));
    cmd.add_option("--psf-beta", psf_beta, "Moffat PSF beta")->check(number_rule("--psf-beta", NumberRule::kFinite));
    auto* sigma = cmd.add_option("--noise-sigma", noise_sigma, "Pixel noise sigma (default LSST i band, 0.59574)")
                      ->check(number_rule("--noise-sigma", NumberRule::kNonNegative));
    cmd.add_flag("--no-noise", no_noise, "Noiseless image")->excludes(sigma);
    cmd.add_option("--noise-image-out", noise_image_out, "Also write an independent pure-noise image for renoising");
    cmd.add_option("--truth-out", truth_out, "Truth catalogue (FITS)");
    cmd.add_option("--psf-out", psf_out, "The PSF image for measurement (64x64, pixel response, centre 32, sum 1)");
    cmd.add_option("-o,--output", output, "Image FITS file")->required();
    cmd.add_option("--dtype", dtype, "float32 or float64 pixels")->check(CLI::IsMember({"float32", "float64"}));
    cmd.add_option("--render-fft", render_fft,
                   "FFT sizes: galsim (GalSim's, >= 128: the default, exact) or compact (the smallest whose folding "
                   "error is < 1e-5 of each stamp's peak: faster, not GalSim's bits)")
        ->check(CLI::IsMember({"galsim", "compact"}));
    cmd.add_option("--noise-generator", noise_generator,
                   "Normal deviates: polar (the default) or boxmuller (vectorised, faster; a different noise field)")
        ->check(CLI::IsMember({"polar", "boxmuller"}));
    cmd.add_flag("--overwrite", overwrite, "Replace existing outputs");
    cmd.add_option("--threads", threads, "Worker threads (0 = the CPUs this process may use)")->check(number_rule("--threads", 0, 1024));
    cmd.add_flag("--local", local, "Run in this process instead of on anacald");
    cmd.add_option("--center-radec", center_radec,
                   "RA,DEC (deg, ICRS) of the image centre in the image's TAN WCS (north up, east left; "
                   "default 150.1,2.2)");
  }

  // The request of the shared pipeline (core/pipeline/simulate.h).
  pipeline::SimulationRequest request() const {
    pipeline::SimulationRequest r;
    r.size = size;
    r.seed = seed;
    r.rotation = rotation;
    r.twin = twin;
    r.shear_sign = shear_sign;
    r.layout = layout;
    r.population = population;
    r.catalog_path = catalog;
    r.fixed_morphology = fixed_morphology;
    r.fixed_hlr = fixed_hlr;
    r.fixed_mag = fixed_mag;
    r.density = density;
    r.spacing = spacing;
    r.pixel_centres = pixel_centres;
    r.pixel_scale = pixel_scale;
    r.psf_fwhm = psf_fwhm;
    r.psf_beta = psf_beta;
    r.noise_sigma = no_noise ? 0.0 : noise_sigma;
    r.noise_image = !noise_image_out.empty();
    r.truth = !truth_out.empty();
    r.psf_image = !psf_out.empty();
    r.float64 = dtype == "float64";
    r.render_fft = render_fft;
    r.noise_generator = noise_generator;
    r.threads = threads;
    if (!center_radec.empty()) {
      const wcs::SkyPosition c = wcs::parse_radec(center_radec, "--center-radec");
      r.center_ra = c.ra;
      r.center_dec = c.dec;
    }
    return r;
  }

  pipeline::SimulationPaths paths() const {
    pipeline::SimulationPaths p;
    p.image = output;
    p.noise_image = noise_image_out;
    p.truth = truth_out;
    p.psf = psf_out;
    p.overwrite = overwrite;
    return p;
  }
};

struct ClusterOptions {
  FieldCommon common;
  double mass = 1e15, concentration = 0, z_lens = 0.25, z_source = 1.0;
  std::string lens_mode = "exact";
  double centre_x = 0, centre_y = 0;

  pipeline::SimulationRequest request() const {
    pipeline::SimulationRequest r = common.request();
    r.kind = pipeline::SimulationKind::kCluster;
    r.mass = mass;
    r.concentration = concentration;
    r.z_lens = z_lens;
    r.z_source = z_source;
    r.lens_mode = lens_mode;
    r.halo_x = centre_x;
    r.halo_y = centre_y;
    return r;
  }
};

struct ConstantShearCliOptions {
  FieldCommon common;
  double g = 0.02;
  int component = 1;
  std::string sign = "+";
  double kappa = 0;

  pipeline::SimulationRequest request() const {
    pipeline::SimulationRequest r = common.request();
    r.kind = pipeline::SimulationKind::kConstantShear;
    r.g = g;
    r.component = component;
    r.sign = sign;
    r.kappa = kappa;
    return r;
  }
};

// Without --local the field is simulated by anacald (cmd_simulate_remote.cpp); with it, here.
void run_field(const FieldCommon& common, const pipeline::SimulationRequest& request, const GlobalOptions& global) {
  const pipeline::SimulationPaths paths = common.paths();
  pipeline::check_simulation_outputs(paths);
  for (const auto& p : paths.all()) io::check_output_path(p, paths.overwrite);  // directory, name: before any work
  if (!common.local) {
    run_simulate_remote(request, paths, global);
    return;
  }
  const pipeline::SimulationResult result = pipeline::simulate_field(request);
  pipeline::write_simulation(result, paths);
  note(global, pipeline::simulation_summary_line(request, result, paths.image));
}

}  // namespace

void register_simulate_fields(CLI::App& simulate, const GlobalOptions& global) {
  using config::NumberRule;
  auto c = std::make_shared<ClusterOptions>();
  CLI::App* cluster = simulate.add_subcommand("cluster", "An NFW cluster field (sources lensed by the halo)");
  cluster->add_option("--mass", c->mass, "M200c in Msun (no h)")
      ->check(number_rule("--mass", NumberRule::kPositive));
  cluster->add_option("--concentration", c->concentration, "c200c (default: the paper's Table value for that mass)")
      ->check(number_rule("--concentration", NumberRule::kPositive));
  cluster->add_option("--z-lens", c->z_lens, "Lens redshift")->check(number_rule("--z-lens", NumberRule::kPositive));
  cluster->add_option("--z-source", c->z_source, "Source redshift")->check(number_rule("--z-source", NumberRule::kPositive));
  cluster->add_option("--lens-mode", c->lens_mode,
                      "exact (default), xlens (lens equation only inside the 50\" box), no-kappa, xlens-no-kappa")
      ->check(CLI::IsMember({"exact", "xlens", "no-kappa", "xlens-no-kappa"}));
  cluster->add_option("--halo-x", c->centre_x, "Halo centre x offset from the patch centre, arcsec")
      ->check(number_rule("--halo-x", NumberRule::kFinite));
  cluster->add_option("--halo-y", c->centre_y, "Halo centre y offset from the patch centre, arcsec")
      ->check(number_rule("--halo-y", NumberRule::kFinite));
  c->common.add_to(*cluster, 5000);
  cluster->callback([c, &global] { run_field(c->common, c->request(), global); });

  auto s = std::make_shared<ConstantShearCliOptions>();
  CLI::App* cs = simulate.add_subcommand("constant-shear", "A constant-shear calibration field");
  cs->add_option("--g", s->g, "|gamma| of the test shear")->check(number_rule("--g", 0.0, 0.99));
  cs->add_option("--component", s->component, "1 or 2")->check(CLI::IsMember({1, 2}));
  cs->add_option("--sign", s->sign, "+, - or 0")->check(CLI::IsMember({"+", "-", "0"}));
  cs->add_option("--kappa", s->kappa, "Convergence")->check(number_rule("--kappa", 0.0, 0.99));
  s->common.add_to(*cs, 4000);
  cs->callback([s, &global] { run_field(s->common, s->request(), global); });
}

}  // namespace anacal::cli
