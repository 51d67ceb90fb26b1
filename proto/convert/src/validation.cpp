#include "anacal/proto_convert/validation.h"

#include "anacal/core/error.h"
#include "anacal/proto_convert/field_rules.h"
#include "anacal/proto_convert/fpfs_settings.h"
#include "anacal/proto_repeated.h"

namespace anacal::proto_convert {
namespace {

using core::ErrorCode;

[[noreturn]] void unspecified(const std::string& field) {
  core::fail(ErrorCode::kInvalidArgument, field + ": unspecified (0) or unknown enum value");
}

// The opt-in speed options; unspecified is the default (clients that predate them).
v1::RenderFft render_fft_to_proto(render::FftRule r) {
  return r == render::FftRule::kCompact ? v1::RENDER_FFT_COMPACT : v1::RENDER_FFT_GALSIM;
}
render::FftRule render_fft_from_proto(v1::RenderFft r) {
  switch (r) {
    case v1::RENDER_FFT_UNSPECIFIED:
    case v1::RENDER_FFT_GALSIM: return render::FftRule::kGalSim;
    case v1::RENDER_FFT_COMPACT: return render::FftRule::kCompact;
    default: core::fail(ErrorCode::kInvalidArgument, "config.render_fft: unknown value " + std::to_string(r));
  }
}
v1::NoiseGenerator noise_generator_to_proto(sim::NoiseGenerator g) {
  return g == sim::NoiseGenerator::kBoxMuller ? v1::NOISE_GENERATOR_BOXMULLER : v1::NOISE_GENERATOR_POLAR;
}
sim::NoiseGenerator noise_generator_from_proto(v1::NoiseGenerator g) {
  switch (g) {
    case v1::NOISE_GENERATOR_UNSPECIFIED:
    case v1::NOISE_GENERATOR_POLAR: return sim::NoiseGenerator::kPolar;
    case v1::NOISE_GENERATOR_BOXMULLER: return sim::NoiseGenerator::kBoxMuller;
    default: core::fail(ErrorCode::kInvalidArgument, "config.noise_generator: unknown value " + std::to_string(g));
  }
}

}  // namespace

config::FpfsSettings from_proto(const v1::ValidationFpfsSettings& p, const std::string& field) {
  // A complete set: read as an FpfsSettings with every field set (the one conversion), so the old
  // message gives exactly what fpfs_settings gives for the same values.
  v1::FpfsSettings m;
  if (!p.preset().empty()) m.set_preset(preset_to_proto(p.preset(), field + ".preset"));
  m.set_npix(p.npix());
  m.set_kmax_thres(p.kmax_thres());
  m.set_bound(p.bound());
  m.set_sigma_shapelets(p.sigma_shapelets());
  m.set_sigma_shapelets1(p.sigma_shapelets1());
  m.set_sigma_shapelets2(p.sigma_shapelets2());
  m.set_pthres(p.pthres());
  m.set_fthres(p.fthres());
  m.set_omega_r2(p.omega_r2());
  m.set_r2_min(p.r2_min());
  m.set_omega_v(p.omega_v());
  m.set_v_min(p.v_min());
  m.set_snr_min(p.snr_min());
  m.set_c0(p.c0());
  m.set_m00_max(p.has_m00_max() ? p.m00_max() : -1.0);  // unset = no upper cut
  switch (p.threshold_units()) {
    case v1::VALIDATION_THRESHOLD_UNITS_ABSOLUTE: m.set_threshold_units(v1::FPFS_THRESHOLD_UNITS_ABSOLUTE); break;
    case v1::VALIDATION_THRESHOLD_UNITS_SIGMA: m.set_threshold_units(v1::FPFS_THRESHOLD_UNITS_SIGMA); break;
    default: unspecified(field + ".threshold_units");
  }
  return fpfs_settings_over(config::FpfsSettings{}, m, field);
}

namespace {

// The estimator of a validation config: exactly one of fpfs_settings and the deprecated fpfs.
// This file is the one reader of the deprecated field.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
template <class Config>
config::FpfsSettings estimator_of(const Config& p) {
  if (p.has_fpfs() && p.has_fpfs_settings())
    bad_field("config.fpfs and config.fpfs_settings are both set: give only config.fpfs_settings (config.fpfs is "
              "deprecated)");
  if (p.has_fpfs()) return from_proto(p.fpfs(), "config.fpfs");
  if (!p.has_fpfs_settings()) bad_field("config.fpfs_settings: missing (the estimator settings are required)");
  return fpfs_settings_over(config::FpfsSettings{}, p.fpfs_settings(), "config.fpfs_settings");
}
#pragma GCC diagnostic pop

}  // namespace

v1::ConstantShearValidationConfig to_proto(const validation::ConstantShearConfig& c) {
  v1::ConstantShearValidationConfig p;
  repeated::assign(p.mutable_gammas(), c.gammas);
  repeated::assign(p.mutable_kappas(), c.kappas);
  for (validation::Population pop : c.populations)
    p.add_populations(pop == validation::Population::kBlended ? v1::VALIDATION_POPULATION_BLENDED
                                                              : v1::VALIDATION_POPULATION_ISOLATED);
  p.set_groups(c.groups);
  p.set_seed(c.seed);
  p.set_pixel_scale(c.pixel_scale);
  p.set_psf_fwhm(c.psf_fwhm);
  p.set_psf_beta(c.psf_beta);
  p.set_noise_sigma(c.noise_sigma);
  p.set_renoise(c.renoise);
  p.set_noiseless_threshold_variance(c.noiseless_threshold_variance);
  *p.mutable_fpfs_settings() = to_proto(c.fpfs);
  p.set_isolated_cells(c.isolated_cells);
  p.set_cell_pixels(c.cell_pixels);
  p.set_isolated_mag_min(c.isolated_mag_min);
  p.set_isolated_mag_max(c.isolated_mag_max);
  p.set_isolated_hlr_min(c.isolated_hlr_min);
  p.set_isolated_anacal_grid(c.isolated_anacal_grid);
  p.set_blended_size(c.blended_size);
  p.set_blended_density(c.blended_density);
  p.set_margin_pixels(c.margin_pixels);
  p.set_blended_positions(c.blended_positions == validation::BlendedPositions::kFixed ? v1::VALIDATION_BLENDED_POSITIONS_FIXED
                                                                                   : v1::VALIDATION_BLENDED_POSITIONS_SHEARED);
  p.set_unit_weight(c.unit_weight);
  p.set_threshold_noise_sigma(c.threshold_noise_sigma);
  p.set_render_fft(render_fft_to_proto(c.render_fft));
  p.set_noise_generator(noise_generator_to_proto(c.noise_generator));
  return p;
}

validation::ConstantShearConfig from_proto(const v1::ConstantShearValidationConfig& p) {
  validation::ConstantShearConfig c;
  c.gammas = repeated::to_vector(p.gammas());
  c.kappas = repeated::to_vector(p.kappas());
  c.populations.clear();
  for (int i = 0; i < p.populations_size(); ++i) {
    switch (p.populations(i)) {
      case v1::VALIDATION_POPULATION_ISOLATED: c.populations.push_back(validation::Population::kIsolated); break;
      case v1::VALIDATION_POPULATION_BLENDED: c.populations.push_back(validation::Population::kBlended); break;
      default: unspecified("config.populations[" + std::to_string(i) + "]");
    }
  }
  c.groups = p.groups();
  c.seed = p.seed();
  c.pixel_scale = p.pixel_scale();
  c.psf_fwhm = p.psf_fwhm();
  c.psf_beta = p.psf_beta();
  c.noise_sigma = p.noise_sigma();
  c.renoise = p.renoise();
  c.noiseless_threshold_variance = p.noiseless_threshold_variance();
  c.fpfs = estimator_of(p);
  c.isolated_cells = p.isolated_cells();
  c.cell_pixels = p.cell_pixels();
  c.isolated_mag_min = p.isolated_mag_min();
  c.isolated_mag_max = p.isolated_mag_max();
  c.isolated_hlr_min = p.isolated_hlr_min();
  c.isolated_anacal_grid = p.isolated_anacal_grid();
  c.blended_size = p.blended_size();
  c.blended_density = p.blended_density();
  c.margin_pixels = p.margin_pixels();
  switch (p.blended_positions()) {
    // Unspecified is the default (sheared), so clients that predate the field keep their meaning.
    case v1::VALIDATION_BLENDED_POSITIONS_UNSPECIFIED:
    case v1::VALIDATION_BLENDED_POSITIONS_SHEARED: c.blended_positions = validation::BlendedPositions::kSheared; break;
    case v1::VALIDATION_BLENDED_POSITIONS_FIXED: c.blended_positions = validation::BlendedPositions::kFixed; break;
    default: unspecified("config.blended_positions");
  }
  c.unit_weight = p.unit_weight();
  c.threshold_noise_sigma = p.threshold_noise_sigma();
  c.render_fft = render_fft_from_proto(p.render_fft());
  c.noise_generator = noise_generator_from_proto(p.noise_generator());
  return c;
}

v1::ValidationLensMode to_proto(validation::ClusterLensMode mode) {
  return mode == validation::ClusterLensMode::kNoKappa ? v1::VALIDATION_LENS_MODE_NO_KAPPA : v1::VALIDATION_LENS_MODE_EXACT;
}

validation::ClusterLensMode from_proto(v1::ValidationLensMode mode, const std::string& field) {
  switch (mode) {
    case v1::VALIDATION_LENS_MODE_EXACT: return validation::ClusterLensMode::kExact;
    case v1::VALIDATION_LENS_MODE_NO_KAPPA: return validation::ClusterLensMode::kNoKappa;
    default: unspecified(field);
  }
}

v1::ClusterValidationConfig to_proto(const validation::ClusterValidationConfig& c) {
  v1::ClusterValidationConfig p;
  for (const lensing::TableHalo& h : c.haloes) {
    v1::ValidationHalo* o = p.add_haloes();
    o->set_m200c_msun(h.m200c_msun);
    o->set_c200c(h.c200c);
  }
  p.set_realisations(c.realisations);
  for (validation::ClusterLensMode m : c.modes) p.add_modes(to_proto(m));
  p.set_seed(c.seed);
  p.set_size(c.size);
  p.set_pixel_scale(c.pixel_scale);
  p.set_psf_fwhm(c.psf_fwhm);
  p.set_psf_beta(c.psf_beta);
  p.set_density_arcmin2(c.density_arcmin2);
  p.set_noise_sigma(c.noise_sigma);
  p.set_renoise(c.renoise);
  p.set_noiseless_threshold_variance(c.noiseless_threshold_variance);
  *p.mutable_fpfs_settings() = to_proto(c.fpfs);
  p.set_z_lens(c.z_lens);
  p.set_z_source(c.z_source);
  repeated::assign(p.mutable_bin_edges_arcsec(), c.bin_edges_arcsec);
  repeated::assign(p.mutable_kappa_edges(), c.kappa_edges);
  repeated::assign(p.mutable_rmin_mpc(), c.rmin_mpc);
  p.set_reference_rmin_mpc(c.reference_rmin_mpc);
  p.set_mcmc_steps(c.mcmc_steps);
  p.set_fit_seed(c.fit_seed);
  repeated::assign(p.mutable_cut_radii_mpc(), c.cut_radii_mpc);
  p.set_bootstrap_resamples(c.bootstrap_resamples);
  p.set_design(c.design == validation::ClusterDesign::kNoiseCancelling ? v1::VALIDATION_DESIGN_NOISE_CANCELLING
                                                                         : v1::VALIDATION_DESIGN_SCENE);
  p.set_render_fft(render_fft_to_proto(c.render_fft));
  p.set_noise_generator(noise_generator_to_proto(c.noise_generator));
  return p;
}

validation::ClusterValidationConfig from_proto(const v1::ClusterValidationConfig& p) {
  validation::ClusterValidationConfig c;
  c.haloes.clear();
  for (const v1::ValidationHalo& h : p.haloes()) c.haloes.push_back({h.m200c_msun(), h.c200c()});
  c.realisations = p.realisations();
  c.modes.clear();
  for (int i = 0; i < p.modes_size(); ++i) c.modes.push_back(from_proto(p.modes(i), "config.modes[" + std::to_string(i) + "]"));
  c.seed = p.seed();
  c.size = p.size();
  c.pixel_scale = p.pixel_scale();
  c.psf_fwhm = p.psf_fwhm();
  c.psf_beta = p.psf_beta();
  c.density_arcmin2 = p.density_arcmin2();
  c.noise_sigma = p.noise_sigma();
  c.renoise = p.renoise();
  c.noiseless_threshold_variance = p.noiseless_threshold_variance();
  c.fpfs = estimator_of(p);
  c.z_lens = p.z_lens();
  c.z_source = p.z_source();
  c.bin_edges_arcsec = repeated::to_vector(p.bin_edges_arcsec());
  c.kappa_edges = repeated::to_vector(p.kappa_edges());
  c.rmin_mpc = repeated::to_vector(p.rmin_mpc());
  c.reference_rmin_mpc = p.reference_rmin_mpc();
  c.mcmc_steps = p.mcmc_steps();
  c.fit_seed = p.fit_seed();
  c.cut_radii_mpc = repeated::to_vector(p.cut_radii_mpc());
  c.bootstrap_resamples = p.bootstrap_resamples();
  switch (p.design()) {
    case v1::VALIDATION_DESIGN_UNSPECIFIED:
    case v1::VALIDATION_DESIGN_SCENE: c.design = validation::ClusterDesign::kScene; break;
    case v1::VALIDATION_DESIGN_NOISE_CANCELLING: c.design = validation::ClusterDesign::kNoiseCancelling; break;
    default: core::fail(ErrorCode::kInvalidArgument, "config.design: unknown value " + std::to_string(p.design()));
  }
  c.render_fft = render_fft_from_proto(p.render_fft());
  c.noise_generator = noise_generator_from_proto(p.noise_generator());
  return c;
}

}  // namespace anacal::proto_convert
