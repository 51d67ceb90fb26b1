#include "anacal/pipeline/simulate.h"

#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/lensing/nfw.h"
#include "anacal/lensing/paper_table.h"
#include "anacal/psf/draw.h"
#include "anacal/psf/moffat.h"
#include "anacal/psf/psf_image.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/field.h"

namespace anacal::pipeline {
namespace {

using core::ErrorCode;

void require(bool ok, const std::string& message) {
  if (!ok) core::fail(ErrorCode::kInvalidArgument, message);
}

bool one_of(const std::string& value, std::initializer_list<const char*> allowed) {
  for (const char* a : allowed)
    if (value == a) return true;
  return false;
}

sim::FieldOptions field_options(const SimulationRequest& r) {
  sim::FieldOptions f;
  f.nx = f.ny = r.size;
  f.pixel_scale = r.pixel_scale;
  f.seed = r.seed;
  f.rotation = r.rotation;
  f.twin = r.twin == "shape" ? sim::TwinKind::kShape : sim::TwinKind::kScene;
  f.shear_sign = r.shear_sign;
  f.layout.kind = r.layout == "grid"          ? sim::LayoutKind::kGrid
                  : r.layout == "hex"         ? sim::LayoutKind::kHex
                  : r.layout == "random_disk" ? sim::LayoutKind::kRandomDisk
                                              : sim::LayoutKind::kRandom;
  if (r.density > 0) f.layout.density_arcmin2 = r.density;
  f.layout.spacing_arcsec = r.spacing;
  f.layout.force_pixel_center = r.pixel_centres;
  if (r.population == "fixed") {
    f.population.kind = sim::PopulationKind::kFixed;
    f.population.fixed.morphology = r.fixed_morphology == "dev" ? sim::FixedMorphology::kDeVaucouleurs
                                    : r.fixed_morphology == "bd" ? sim::FixedMorphology::kBulgeDisk
                                                                 : sim::FixedMorphology::kExponential;
    f.population.fixed.hlr = r.fixed_hlr;
    f.population.fixed.mag = r.fixed_mag;
  } else if (r.population == "catalog") {
    f.population.kind = sim::PopulationKind::kCatalog;
    f.population.catalog = std::make_shared<sim::CatalogPopulation>(io::read_fits_table(r.catalog_path));
  }
  f.noise_sigma = r.noise_sigma;
  f.renoise_image = r.noise_image;
  f.noise_generator = sim::parse_noise_generator(r.noise_generator);
  f.threads = r.threads;
  f.stop = r.stop;
  return f;
}

// The lens cards of a cluster field, and its lensing model.
sim::SourceLensingModel cluster_model(const SimulationRequest& o, io::Header& h) {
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
  lo.centre_x = o.halo_x;
  lo.centre_y = o.halo_y;
  const sim::LensMode mode = o.lens_mode.rfind("xlens", 0) == 0 ? sim::LensMode::kNfwXlens : sim::LensMode::kNfwExact;
  auto model = sim::SourceLensingModel::nfw(halo.lens(), mode, lo);

  const auto& p = halo.params();
  h.set("SIMKIND", "cluster", "NFW cluster field");
  h.set("LENSMODE", o.lens_mode, "exact, xlens (50\" window), no-kappa, xlens-no-kappa");
  h.set("M200C", o.mass, "[Msun] halo mass M200c (no h), w.r.t. rho_crit(z_lens)");
  h.set("C200C", c, "concentration c200c");
  h.set("ZLENS", o.z_lens, "lens redshift");
  h.set("ZSOURCE", o.z_source, "source redshift (all sources)");
  h.set("HALOX", o.halo_x, "[arcsec] halo centre from the patch centre");
  h.set("HALOY", o.halo_y, "[arcsec] halo centre from the patch centre");
  h.set("COSMO", "planck18", "astropy Planck18 (flat LCDM, massive neutrinos)");
  h.set("H0", 67.66, "[km/s/Mpc]");
  h.set("OM0", 0.30966, "Omega_m0");
  h.set("CONSTSET", "lenstronomy", "physical constants of the lensing truth");
  h.set("THETAS", p.theta_s_arcsec, "[arcsec] NFW scale radius");
  h.set("KAPPAS", p.kappa_s, "NFW kappa_s");
  h.set("R200", p.r200_mpc, "[Mpc] r200c (physical)");
  h.set("SIGCRIT", p.sigma_crit_msun_mpc2, "[Msun/Mpc^2] Sigma_crit");
  h.set("GMAX", lo.g_max, "|g| clip");
  return model;
}

sim::SourceLensingModel constant_shear_model(const SimulationRequest& o, io::Header& h) {
  sim::ConstantShearOptions cs;
  cs.component = o.component;
  cs.value = o.g;
  cs.sign_digit = o.sign == "-" ? 0 : o.sign == "+" ? 1 : 2;
  cs.kappa = o.kappa;
  h.set("SIMKIND", "constant-shear", "constant shear test field");
  h.set("SHEARCMP", o.component, "component carrying the test shear");
  h.set("SHEARVAL", o.g, "|gamma| of the test (applied as shear; g = gamma/(1-kappa))");
  h.set("SHEARSGN", o.sign, "sign: +, - or 0");
  h.set("KAPPA", o.kappa, "convergence");
  return sim::SourceLensingModel::constant_shear(cs);
}

}  // namespace

void validate_simulation_request(const SimulationRequest& r) {
  require(r.size >= 64 && r.size <= 20000, "size: " + std::to_string(r.size) + " is outside [64, 20000] pixels");
  require(r.rotation == 0 || r.rotation == 1, "rotation: must be 0 or 1");
  require(one_of(r.twin, {"scene", "shape"}), "twin: '" + r.twin + "' is not scene or shape");
  require(r.shear_sign == 1 || r.shear_sign == -1, "shear_sign: must be 1 or -1, got " + std::to_string(r.shear_sign));
  require(one_of(r.layout, {"random", "random_disk", "grid", "hex"}), "layout: '" + r.layout + "' is not random, random_disk, grid or hex");
  require(one_of(r.population, {"catsim", "fixed", "catalog"}), "population: '" + r.population + "' is not catsim, fixed or catalog");
  if (r.population == "catalog")
    require(!r.catalog_path.empty(), "population catalog needs a catalog (--catalog FILE)");
  require(one_of(r.fixed_morphology, {"exp", "dev", "bd"}), "fixed_morphology: '" + r.fixed_morphology + "' is not exp, dev or bd");
  require(r.fixed_hlr > 0, "fixed_hlr: must be positive");
  require(std::isfinite(r.fixed_mag), "fixed_mag: must be finite");
  require(r.density >= 0 && r.density <= 1e5, "density: outside [0, 1e5] per arcmin^2");
  require(r.spacing > 0, "spacing: must be positive");
  require(r.pixel_scale > 0, "pixel_scale: must be positive");
  require(r.psf_fwhm > 0, "psf_fwhm: must be positive");
  require(std::isfinite(r.psf_beta), "psf_beta: must be finite");
  require(r.noise_sigma >= 0 && std::isfinite(r.noise_sigma), "noise_sigma: must be >= 0");
  require(r.threads >= 0 && r.threads <= 1024, "threads: outside [0, 1024]");
  require(one_of(r.render_fft, {"galsim", "compact"}), "render_fft: '" + r.render_fft + "' is not galsim or compact");
  require(one_of(r.noise_generator, {"polar", "boxmuller"}),
          "noise_generator: '" + r.noise_generator + "' is not polar or boxmuller");
  if (r.kind == SimulationKind::kCluster) {
    require(r.mass > 0 && std::isfinite(r.mass), "mass: must be positive");
    require(r.concentration >= 0, "concentration: must be positive (0 = the paper's Table value)");
    require(r.z_lens > 0, "z_lens: must be positive");
    require(r.z_source > 0, "z_source: must be positive");
    require(one_of(r.lens_mode, {"exact", "xlens", "no-kappa", "xlens-no-kappa"}),
            "lens_mode: '" + r.lens_mode + "' is not exact, xlens, no-kappa or xlens-no-kappa");
  } else {
    require(r.g >= 0 && r.g <= 0.99, "g: outside [0, 0.99]");
    require(r.component == 1 || r.component == 2, "component: must be 1 or 2");
    require(one_of(r.sign, {"+", "-", "0"}), "sign: '" + r.sign + "' is not +, - or 0");
    require(r.kappa >= 0 && r.kappa <= 0.99, "kappa: outside [0, 0.99]");
  }
  require(std::isfinite(r.center_ra) && r.center_ra >= 0 && r.center_ra < 360, "center_ra: outside [0, 360) deg");
  require(std::isfinite(r.center_dec) && std::fabs(r.center_dec) <= 90, "center_dec: outside [-90, 90] deg");
  if (r.max_pixels > 0 && r.size * r.size > r.max_pixels)
    core::fail(ErrorCode::kResourceExhausted, "size: " + std::to_string(r.size) + "^2 pixels exceed the limit of " +
                                                  std::to_string(r.max_pixels) + " pixels");
}

void add_tan_wcs(io::Header& h, std::int64_t nx, std::int64_t ny, double pixel_scale, double ra, double dec) {
  const double step = pixel_scale / 3600.0;
  h.set("WCSAXES", 2, "celestial WCS: TAN, north up, east left");
  h.set("CTYPE1", "RA---TAN", "gnomonic projection");
  h.set("CTYPE2", "DEC--TAN", "gnomonic projection");
  h.set("CUNIT1", "deg", "");
  h.set("CUNIT2", "deg", "");
  h.set("CRPIX1", 0.5 * static_cast<double>(nx - 1) + 1.0, "image centre (FITS pixels are 1-based)");
  h.set("CRPIX2", 0.5 * static_cast<double>(ny - 1) + 1.0, "image centre (FITS pixels are 1-based)");
  h.set("CRVAL1", ra, "[deg] RA of the image centre");
  h.set("CRVAL2", dec, "[deg] Dec of the image centre");
  h.set("CD1_1", -step, "[deg/pix] east left: RA decreases along x");
  h.set("CD1_2", 0.0, "[deg/pix]");
  h.set("CD2_1", 0.0, "[deg/pix]");
  h.set("CD2_2", step, "[deg/pix] north up");
  h.set("RADESYS", "ICRS", "");
}

SimulationResult simulate_field(const SimulationRequest& o) {
  validate_simulation_request(o);
  io::Header header;
  const auto model = o.kind == SimulationKind::kCluster ? cluster_model(o, header) : constant_shear_model(o, header);
  const auto psf = std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(o.psf_beta, o.psf_fwhm));
  render::RenderSettings rs;
  rs.pixel_scale = o.pixel_scale;
  rs.fft_rule = render::parse_fft_rule(o.render_fft);
  const render::Renderer renderer(psf, rs);
  const sim::FieldOptions fo = field_options(o);
  sim::FieldResult r = sim::simulate_field(fo, model, renderer);

  SimulationResult out;
  sim::describe_field(fo, header);
  header.set("PSFMODEL", "moffat", "PSF profile (untruncated)");
  header.set("PSFFWHM", o.psf_fwhm, "[arcsec] PSF FWHM");
  header.set("PSFBETA", o.psf_beta, "Moffat beta");
  header.set("PIXSCALE", o.pixel_scale, "[arcsec/pixel] pixel scale");
  add_tan_wcs(header, o.size, o.size, o.pixel_scale, o.center_ra, o.center_dec);
  header.set("MAGZERO", 30.0, "magnitude zero point");
  header.set("METHOD", "auto", "GalSim drawImage method reproduced (with the pixel)");
  header.set("RENDFFT", render::fft_rule_name(rs.fft_rule),
             rs.fft_rule == render::FftRule::kCompact ? "FFT sizes: smallest with folding < 1e-5 of peak"
                                                      : "FFT sizes: GalSim's (>= GSMINFFT)");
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

  out.sources = static_cast<std::int64_t>(r.truth.size());
  out.rendered = passed;
  out.in_field = static_cast<std::int64_t>(r.drawn);
  out.lensing_seconds = r.lensing_seconds;
  out.render_seconds = r.render_seconds;
  out.noise_seconds = r.noise_seconds;
  out.total_seconds = r.total_seconds;
  out.pixel_type = o.float64 ? io::PixelType::kFloat64 : io::PixelType::kFloat32;
  if (r.noise_image) {
    out.noise_header = header;
    out.noise_header.set("NOISEFLD", "renoise", "independent pure-noise field for renoising");
    out.noise_image = std::move(r.noise_image);
  }
  if (o.truth) {
    io::Table truth = sim::truth_table(r.truth);
    for (const auto& card : header.cards()) truth.header().set(card.key, card.value, card.comment);
    out.truth = std::move(truth);
  }
  if (o.psf_image) {
    psf::DrawOptions d;
    d.pixel_scale = o.pixel_scale;
    out.psf_image = psf::prepare_psf_image(psf::draw(*psf, d)).image;
    io::Header& ph = out.psf_header;
    ph.set("PSFMODEL", "moffat", "PSF profile (untruncated)");
    ph.set("FWHM", o.psf_fwhm, "[arcsec] PSF FWHM");
    ph.set("BETA", o.psf_beta, "Moffat beta");
    ph.set("PIXSCALE", o.pixel_scale, "[arcsec/pixel] pixel scale");
    ph.set("METHOD", "auto", "with the pixel response; centre on pixel N/2; sum 1");
  }
  out.image = std::move(r.image);
  out.header = std::move(header);
  return out;
}

std::vector<std::string> SimulationPaths::all() const {
  std::vector<std::string> v;
  for (const auto* p : {&image, &noise_image, &truth, &psf})
    if (!p->empty()) v.push_back(*p);
  return v;
}

void check_simulation_outputs(const SimulationPaths& paths) {
  if (paths.image.empty()) core::fail(ErrorCode::kInvalidArgument, "the image output path is empty");
  // Two outputs naming one file (e.g. --truth-out = -o) would leave only the last one written.
  io::check_outputs_distinct(paths.all());
  for (const auto& p : paths.all()) {
    std::error_code ec;  // a bad name (too long) is the writer's, or io::check_output_path's, to report
    if (!paths.overwrite && std::filesystem::exists(p, ec))
      core::fail(ErrorCode::kAlreadyExists, p + ": exists (use --overwrite to replace it)");
  }
}

std::vector<std::string> write_simulation(const SimulationResult& r, const SimulationPaths& paths) {
  std::vector<std::string> written;
  io::ImageWriteOptions iw;
  iw.pixel_type = r.pixel_type;
  iw.overwrite = paths.overwrite;
  io::write_image(paths.image, r.image, r.header, iw);
  written.push_back(paths.image);
  if (r.noise_image && !paths.noise_image.empty()) {
    io::write_image(paths.noise_image, *r.noise_image, r.noise_header, iw);
    written.push_back(paths.noise_image);
  }
  if (r.truth && !paths.truth.empty()) {
    io::TableWriteOptions tw;
    tw.overwrite = paths.overwrite;
    tw.extname = "TRUTH";
    io::write_fits_table(paths.truth, *r.truth, tw);
    written.push_back(paths.truth);
  }
  if (r.psf_image && !paths.psf.empty()) {
    io::ImageWriteOptions pw;
    pw.overwrite = paths.overwrite;
    io::write_image(paths.psf, *r.psf_image, r.psf_header, pw);
    written.push_back(paths.psf);
  }
  return written;
}

std::string simulation_summary_line(const SimulationRequest& o, const SimulationResult& r, const std::string& image_path) {
  std::ostringstream msg;
  msg.precision(4);
  msg << image_path << ": " << o.size << "x" << o.size << ", " << r.sources << " sources, " << r.rendered
      << " rendered (" << r.in_field << " reach the image), " << r.total_seconds << " s (lensing " << r.lensing_seconds
      << " s, rendering " << r.render_seconds << " s, noise " << r.noise_seconds << " s)";
  return msg.str();
}

}  // namespace anacal::pipeline
