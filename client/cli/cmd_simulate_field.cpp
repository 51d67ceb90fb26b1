// `anacal-cli simulate cluster` and `simulate constant-shear`: a whole field (image, truth
// catalogue, optional renoising noise image and PSF image) from core/sim's simulate_field.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/version.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/table.h"
#include "anacal/lensing/nfw.h"
#include "anacal/lensing/paper_table.h"
#include "anacal/psf/draw.h"
#include "anacal/psf/moffat.h"
#include "anacal/psf/psf_image.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/field.h"
#include "anacal/sim/noise.h"
#include "commands.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;

// Options every field simulation takes.
struct FieldCommon {
  std::int64_t size = 5000;
  std::uint64_t seed = 0;
  int rotation = 0;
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
  bool overwrite = false;
  bool local = false;  // accepted for symmetry with measure; simulations always run in-process for now
  int threads = 0;

  void add_to(CLI::App& cmd, std::int64_t default_size) {
    size = default_size;
    cmd.add_option("--size", size, "Image side in pixels")->check(CLI::Range(64, 20000));
    cmd.add_option("--seed", seed, "Galaxy seed (a rotated pair shares it; noise is seeded from it and --rotation)");
    cmd.add_option("--rotation", rotation, "0, or 1 for the 90-degree twin")->check(CLI::IsMember({0, 1}));
    cmd.add_option("--layout", layout, "random, random_disk, grid or hex")
        ->check(CLI::IsMember({"random", "random_disk", "grid", "hex"}));
    cmd.add_option("--population", population, "catsim (synthetic CatSim stand-in), fixed, or catalog")
        ->check(CLI::IsMember({"catsim", "fixed", "catalog"}));
    cmd.add_option("--catalog", catalog, "CatSim-format FITS table for --population catalog")->check(CLI::ExistingFile);
    cmd.add_option("--fixed-morphology", fixed_morphology, "fixed population: exp, dev or bd (50/50 bulge + disk)")
        ->check(CLI::IsMember({"exp", "dev", "bd"}));
    cmd.add_option("--fixed-hlr", fixed_hlr, "fixed population: half-light radius in arcsec")->check(CLI::PositiveNumber);
    cmd.add_option("--fixed-mag", fixed_mag, "fixed population: magnitude (zero point 30)");
    cmd.add_option("--density", density, "Sources per arcmin^2 for random layouts (default 238.3)")
        ->check(CLI::Range(0.0, 1e5));
    cmd.add_option("--spacing", spacing, "Grid/hex spacing in arcsec")->check(CLI::PositiveNumber);
    cmd.add_flag("--pixel-centres", pixel_centres, "Put every source on a pixel centre");
    cmd.add_option("--pixel-scale", pixel_scale, "arcsec/pixel")->check(CLI::PositiveNumber);
    cmd.add_option("--psf-fwhm", psf_fwhm, "Moffat PSF FWHM in arcsec")->check(CLI::PositiveNumber);
    cmd.add_option("--psf-beta", psf_beta, "Moffat PSF beta");
    auto* sigma = cmd.add_option("--noise-sigma", noise_sigma, "Pixel noise sigma (default LSST i band, 0.59574)")
                      ->check(CLI::NonNegativeNumber);
    cmd.add_flag("--no-noise", no_noise, "Noiseless image")->excludes(sigma);
    cmd.add_option("--noise-image-out", noise_image_out, "Also write an independent pure-noise image for renoising");
    cmd.add_option("--truth-out", truth_out, "Truth catalogue (FITS)");
    cmd.add_option("--psf-out", psf_out, "The PSF image for measurement (64x64, pixel response, centre 32, sum 1)");
    cmd.add_option("-o,--output", output, "Image FITS file")->required();
    cmd.add_option("--dtype", dtype, "float32 or float64 pixels")->check(CLI::IsMember({"float32", "float64"}));
    cmd.add_flag("--overwrite", overwrite, "Replace existing outputs");
    cmd.add_option("--threads", threads, "Worker threads (0 = the CPUs this process may use)")->check(CLI::Range(0, 1024));
    cmd.add_flag("--local", local, "Run in this process (simulations run in-process until anacald serves them)");
  }

  std::vector<std::string> outputs() const {
    std::vector<std::string> v = {output};
    for (const auto* p : {&noise_image_out, &truth_out, &psf_out})
      if (!p->empty()) v.push_back(*p);
    return v;
  }

  // Fails before any work if an output exists and --overwrite was not given.
  void check_outputs() const {
    if (overwrite) return;
    for (const auto& p : outputs())
      if (std::filesystem::exists(p))
        core::fail(ErrorCode::kAlreadyExists, p + ": exists (use --overwrite to replace it)");
  }

  sim::FieldOptions field_options() const {
    sim::FieldOptions f;
    f.nx = f.ny = size;
    f.pixel_scale = pixel_scale;
    f.seed = seed;
    f.rotation = rotation;
    f.layout.kind = layout == "grid"          ? sim::LayoutKind::kGrid
                    : layout == "hex"         ? sim::LayoutKind::kHex
                    : layout == "random_disk" ? sim::LayoutKind::kRandomDisk
                                              : sim::LayoutKind::kRandom;
    if (density > 0) f.layout.density_arcmin2 = density;
    f.layout.spacing_arcsec = spacing;
    f.layout.force_pixel_center = pixel_centres;
    if (population == "fixed") {
      f.population.kind = sim::PopulationKind::kFixed;
      f.population.fixed.morphology = fixed_morphology == "dev" ? sim::FixedMorphology::kDeVaucouleurs
                                      : fixed_morphology == "bd" ? sim::FixedMorphology::kBulgeDisk
                                                                 : sim::FixedMorphology::kExponential;
      f.population.fixed.hlr = fixed_hlr;
      f.population.fixed.mag = fixed_mag;
    } else if (population == "catalog") {
      if (catalog.empty()) core::fail(ErrorCode::kInvalidArgument, "--population catalog needs --catalog FILE");
      f.population.kind = sim::PopulationKind::kCatalog;
      f.population.catalog = std::make_shared<sim::CatalogPopulation>(io::read_fits_table(catalog));
    }
    f.noise_sigma = no_noise ? 0.0 : noise_sigma;
    f.renoise_image = !noise_image_out.empty();
    f.threads = threads;
    return f;
  }
};

void write_outputs(const FieldCommon& c, const sim::FieldOptions& fo, const sim::FieldResult& r, const psf::Moffat& psf,
                   io::Header header, const GlobalOptions& global) {
  sim::describe_field(fo, header);
  header.set("PSFMODEL", "moffat", "PSF profile (untruncated)");
  header.set("PSFFWHM", c.psf_fwhm, "[arcsec] PSF FWHM");
  header.set("PSFBETA", c.psf_beta, "Moffat beta");
  header.set("PIXSCALE", c.pixel_scale, "[arcsec/pixel] pixel scale");
  header.set("MAGZERO", 30.0, "magnitude zero point");
  header.set("METHOD", "auto", "GalSim drawImage method reproduced (with the pixel)");
  const psf::GSParams gs;
  header.set("GSFOLD", gs.folding_threshold, "GSParams folding_threshold");
  header.set("GSMAXK", gs.maxk_threshold, "GSParams maxk_threshold");
  header.set("GSKACC", gs.kvalue_accuracy, "GSParams kvalue_accuracy");
  header.set("GSMINFFT", gs.minimum_fft_size, "GSParams minimum_fft_size");
  header.set("GSMAXFFT", gs.maximum_fft_size, "GSParams maximum_fft_size");
  header.set("NSOURCE", static_cast<std::int64_t>(r.truth.size()), "sources simulated");
  std::int64_t passed = 0;
  for (const auto& t : r.truth) passed += t.drawn;
  header.set("NDRAWN", passed, "sources rendered (truth column drawn)");
  header.set("NINFIELD", static_cast<std::int64_t>(r.drawn), "of them with light inside the image");
  io::ImageWriteOptions iw;
  iw.pixel_type = c.dtype == "float64" ? io::PixelType::kFloat64 : io::PixelType::kFloat32;
  iw.overwrite = c.overwrite;
  io::write_image(c.output, r.image, header, iw);
  if (r.noise_image) {
    io::Header nh = header;
    nh.set("NOISEFLD", "renoise", "independent pure-noise field for renoising");
    io::write_image(c.noise_image_out, *r.noise_image, nh, iw);
  }
  if (!c.truth_out.empty()) {
    io::Table truth = sim::truth_table(r.truth);
    for (const auto& card : header.cards()) truth.header().set(card.key, card.value, card.comment);
    io::TableWriteOptions tw;
    tw.overwrite = c.overwrite;
    tw.extname = "TRUTH";
    io::write_fits_table(c.truth_out, truth, tw);
  }
  if (!c.psf_out.empty()) {
    psf::DrawOptions d;
    d.pixel_scale = c.pixel_scale;
    const psf::PreparedPsf p = psf::prepare_psf_image(psf::draw(psf, d));
    io::Header ph;
    ph.set("PSFMODEL", "moffat", "PSF profile (untruncated)");
    ph.set("FWHM", c.psf_fwhm, "[arcsec] PSF FWHM");
    ph.set("BETA", c.psf_beta, "Moffat beta");
    ph.set("PIXSCALE", c.pixel_scale, "[arcsec/pixel] pixel scale");
    ph.set("METHOD", "auto", "with the pixel response; centre on pixel N/2; sum 1");
    io::ImageWriteOptions pw;
    pw.overwrite = c.overwrite;
    io::write_image(c.psf_out, p.image, ph, pw);
  }
  std::ostringstream msg;
  msg.precision(4);
  msg << c.output << ": " << c.size << "x" << c.size << ", " << r.truth.size() << " sources, " << passed
      << " rendered (" << r.drawn << " reach the image), " << r.total_seconds << " s (lensing " << r.lensing_seconds << " s, rendering " << r.render_seconds
      << " s, noise " << r.noise_seconds << " s)";
  note(global, msg.str());
}

struct ClusterOptions {
  FieldCommon common;
  double mass = 1e15, concentration = 0, z_lens = 0.25, z_source = 1.0;
  std::string lens_mode = "exact";
  double centre_x = 0, centre_y = 0;
};

void run_cluster(const ClusterOptions& o, const GlobalOptions& global) {
  o.common.check_outputs();
  double c = o.concentration;
  if (c == 0) {
    const auto table = lensing::paper_table_concentration(o.mass);
    if (!table)
      core::fail(ErrorCode::kInvalidArgument,
                 "--concentration is needed for a mass that is not in the paper's Table (1e14 ... 1.1e15)");
    c = *table;
  }
  const lensing::NfwHalo halo(o.mass, c, o.z_lens, o.z_source);
  sim::NfwLensingOptions lo;
  lo.no_kappa = o.lens_mode == "no-kappa" || o.lens_mode == "xlens-no-kappa";
  lo.centre_x = o.centre_x;
  lo.centre_y = o.centre_y;
  const sim::LensMode mode = o.lens_mode.rfind("xlens", 0) == 0 ? sim::LensMode::kNfwXlens : sim::LensMode::kNfwExact;
  const auto model = sim::SourceLensingModel::nfw(halo.lens(), mode, lo);
  const auto psf = std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(o.common.psf_beta, o.common.psf_fwhm));
  render::RenderSettings rs;
  rs.pixel_scale = o.common.pixel_scale;
  const render::Renderer renderer(psf, rs);
  const sim::FieldOptions fo = o.common.field_options();
  const sim::FieldResult r = sim::simulate_field(fo, model, renderer);

  const auto& p = halo.params();
  io::Header h;
  h.set("SIMKIND", "cluster", "NFW cluster field");
  h.set("LENSMODE", o.lens_mode, "exact, xlens (50\" window), no-kappa, xlens-no-kappa");
  h.set("M200C", o.mass, "[Msun] halo mass M200c (no h), w.r.t. rho_crit(z_lens)");
  h.set("C200C", c, "concentration c200c");
  h.set("ZLENS", o.z_lens, "lens redshift");
  h.set("ZSOURCE", o.z_source, "source redshift (all sources)");
  h.set("HALOX", o.centre_x, "[arcsec] halo centre from the patch centre");
  h.set("HALOY", o.centre_y, "[arcsec] halo centre from the patch centre");
  h.set("COSMO", "planck18", "astropy Planck18 (flat LCDM, massive neutrinos)");
  h.set("H0", 67.66, "[km/s/Mpc]");
  h.set("OM0", 0.30966, "Omega_m0");
  h.set("CONSTSET", "lenstronomy", "physical constants of the lensing truth");
  h.set("THETAS", p.theta_s_arcsec, "[arcsec] NFW scale radius");
  h.set("KAPPAS", p.kappa_s, "NFW kappa_s");
  h.set("R200", p.r200_mpc, "[Mpc] r200c (physical)");
  h.set("SIGCRIT", p.sigma_crit_msun_mpc2, "[Msun/Mpc^2] Sigma_crit");
  h.set("GMAX", lo.g_max, "|g| clip");
  write_outputs(o.common, fo, r, *psf, h, global);
}

struct ConstantShearCliOptions {
  FieldCommon common;
  double g = 0.02;
  int component = 1;
  std::string sign = "+";
  double kappa = 0;
};

void run_constant_shear(const ConstantShearCliOptions& o, const GlobalOptions& global) {
  o.common.check_outputs();
  sim::ConstantShearOptions cs;
  cs.component = o.component;
  cs.value = o.g;
  cs.sign_digit = o.sign == "-" ? 0 : o.sign == "+" ? 1 : 2;
  cs.kappa = o.kappa;
  const auto model = sim::SourceLensingModel::constant_shear(cs);
  const auto psf = std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(o.common.psf_beta, o.common.psf_fwhm));
  render::RenderSettings rs;
  rs.pixel_scale = o.common.pixel_scale;
  const render::Renderer renderer(psf, rs);
  const sim::FieldOptions fo = o.common.field_options();
  const sim::FieldResult r = sim::simulate_field(fo, model, renderer);
  io::Header h;
  h.set("SIMKIND", "constant-shear", "constant shear test field");
  h.set("SHEARCMP", o.component, "component carrying the test shear");
  h.set("SHEARVAL", o.g, "|gamma| of the test (applied as shear; g = gamma/(1-kappa))");
  h.set("SHEARSGN", o.sign, "sign: +, - or 0");
  h.set("KAPPA", o.kappa, "convergence");
  write_outputs(o.common, fo, r, *psf, h, global);
}

}  // namespace

void register_simulate_fields(CLI::App& simulate, const GlobalOptions& global) {
  auto c = std::make_shared<ClusterOptions>();
  CLI::App* cluster = simulate.add_subcommand("cluster", "An NFW cluster field (sources lensed by the halo)");
  cluster->add_option("--mass", c->mass, "M200c in Msun (no h)")->check(CLI::PositiveNumber);
  cluster->add_option("--concentration", c->concentration, "c200c (default: the paper's Table value for that mass)")
      ->check(CLI::PositiveNumber);
  cluster->add_option("--z-lens", c->z_lens, "Lens redshift")->check(CLI::PositiveNumber);
  cluster->add_option("--z-source", c->z_source, "Source redshift")->check(CLI::PositiveNumber);
  cluster->add_option("--lens-mode", c->lens_mode,
                      "exact (default), xlens (lens equation only inside the 50\" box), no-kappa, xlens-no-kappa")
      ->check(CLI::IsMember({"exact", "xlens", "no-kappa", "xlens-no-kappa"}));
  cluster->add_option("--halo-x", c->centre_x, "Halo centre x offset from the patch centre, arcsec");
  cluster->add_option("--halo-y", c->centre_y, "Halo centre y offset from the patch centre, arcsec");
  c->common.add_to(*cluster, 5000);
  cluster->callback([c, &global] { run_cluster(*c, global); });

  auto s = std::make_shared<ConstantShearCliOptions>();
  CLI::App* cs = simulate.add_subcommand("constant-shear", "A constant-shear calibration field");
  cs->add_option("--g", s->g, "|gamma| of the test shear")->check(CLI::Range(0.0, 0.99));
  cs->add_option("--component", s->component, "1 or 2")->check(CLI::IsMember({1, 2}));
  cs->add_option("--sign", s->sign, "+, - or 0")->check(CLI::IsMember({"+", "-", "0"}));
  cs->add_option("--kappa", s->kappa, "Convergence")->check(CLI::Range(0.0, 0.99));
  s->common.add_to(*cs, 4000);
  cs->callback([s, &global] { run_constant_shear(*s, global); });
}

}  // namespace anacal::cli
