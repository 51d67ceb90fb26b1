// proto <-> core conversions shared by the CLI and the daemon (proto/convert): round trips keep
// every field, unknown enum values are refused naming the field, and every EstimatorConfig scalar
// maps to its settings key.
#include <gtest/gtest.h>

#include <google/protobuf/descriptor.h>

#include <map>
#include <string>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/proto_convert/estimator.h"
#include "anacal/proto_convert/fit.h"
#include "anacal/proto_convert/simulate.h"
#include "anacal/proto_convert/validation.h"
#include "tiny_configs.h"

namespace anacal::proto_convert {
namespace {

using namespace anacal::testing;

// blended_positions: a request that predates the field (0, unspecified) means the scene-sheared
// default, as the CLI's; a value outside the enum is a bad request, never silently sheared.
TEST(ValidationConvert, BlendedPositionsUnspecifiedIsShearedAndUnknownIsRejected) {
  v1::ConstantShearValidationConfig p = proto_convert::to_proto(tiny_constant_shear(2));
  p.set_blended_positions(v1::VALIDATION_BLENDED_POSITIONS_UNSPECIFIED);
  EXPECT_EQ(proto_convert::from_proto(p).blended_positions, validation::BlendedPositions::kSheared);
  EXPECT_EQ(validation::fingerprint(proto_convert::from_proto(p)), validation::fingerprint(tiny_constant_shear(2)));
  p.set_blended_positions(static_cast<v1::ValidationBlendedPositions>(7));
  try {
    proto_convert::from_proto(p);
    ADD_FAILURE() << "an unknown blended_positions value was accepted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("blended_positions"), std::string::npos) << e.what();
  }
}

TEST(ValidationConvert, RoundTripKeepsEveryField) {
  validation::ConstantShearConfig c = tiny_constant_shear(5);
  c.populations = {validation::Population::kBlended, validation::Population::kIsolated};
  c.fpfs.m00_max = std::nullopt;
  c.fpfs.threshold_units = config::ThresholdUnits::kSigma;
  c.fpfs.sigma_shapelets1 = 0.7;
  c.noise_sigma = 0;
  c.isolated_anacal_grid = true;
  c.blended_positions = validation::BlendedPositions::kFixed;
  c.unit_weight = true;
  c.threshold_noise_sigma = 0.4;
  const validation::ConstantShearConfig back = proto_convert::from_proto(proto_convert::to_proto(c));
  EXPECT_EQ(validation::fingerprint(back), validation::fingerprint(c));
  EXPECT_EQ(back.populations, c.populations);
  EXPECT_EQ(back.groups, 5);
  EXPECT_FALSE(back.fpfs.m00_max.has_value());
  EXPECT_EQ(back.fpfs.threshold_units, config::ThresholdUnits::kSigma);
  EXPECT_EQ(back.fpfs.sigma_shapelets1, 0.7);
  EXPECT_TRUE(back.isolated_anacal_grid);
  EXPECT_EQ(back.blended_positions, validation::BlendedPositions::kFixed);
  EXPECT_TRUE(back.unit_weight);
  EXPECT_EQ(back.threshold_noise_sigma, 0.4);

  validation::ClusterValidationConfig k = tiny_cluster(3);
  k.mcmc_steps = 10;
  k.fit_seed = 99;
  k.bootstrap_resamples = 17;
  const validation::ClusterValidationConfig kb = proto_convert::from_proto(proto_convert::to_proto(k));
  EXPECT_EQ(validation::cluster_fingerprint(kb), validation::cluster_fingerprint(k));
  EXPECT_EQ(kb.rmin_mpc, k.rmin_mpc);
  EXPECT_EQ(kb.cut_radii_mpc, k.cut_radii_mpc);
  EXPECT_EQ(kb.reference_rmin_mpc, k.reference_rmin_mpc);
  EXPECT_EQ(kb.mcmc_steps, 10);
  EXPECT_EQ(kb.fit_seed, 99u);
  EXPECT_EQ(kb.bootstrap_resamples, 17);
  EXPECT_EQ(kb.modes, k.modes);
  ASSERT_EQ(kb.haloes.size(), 1u);
  EXPECT_EQ(kb.haloes[0].c200c, 4.0);
}

// Every scalar field of EstimatorConfig reaches the settings key of its name, typed: found by
// reflection, so a field added to the proto without a settings key (or with a value this table
// lacks) fails here; each field set alone equals the same value given as a --set, and differs from
// the defaults (so it is not silently dropped).
TEST(EstimatorFields, EveryScalarFieldMapsToItsSettingsKey) {
  const std::map<std::string, std::string> valid_value = {
      {"npix", "48"},         {"sigma_shapelets", "0.45"}, {"kmax_thres", "1e-10"}, {"bound", "30"},
      {"fthres", "7.5"},      {"pthres", "0.1"},           {"snr_min", "6.5"},      {"r2_min", "0.06"},
      {"omega_r2", "4.1"},    {"v_min", "0.4"},            {"omega_v", "0.8"},      {"c0", "7.1"},
      {"m00_max", "400"},     {"mag_zero", "27"},          {"noise_variance", "0.3"}, {"pixel_scale", "0.168"}};
  const google::protobuf::Descriptor& d = *v1::EstimatorConfig::descriptor();
  int scalar_fields = 0;
  for (int i = 0; i < d.field_count(); ++i)
    if (!d.field(i)->is_repeated() && d.field(i)->name() != "preset") ++scalar_fields;
  ASSERT_EQ(estimator_fields().size(), static_cast<std::size_t>(scalar_fields));
  const config::Settings defaults;
  for (const EstimatorField& f : estimator_fields()) {
    SCOPED_TRACE(f.field->name());
    ASSERT_TRUE(valid_value.count(f.field->name())) << "a new EstimatorConfig field: add a valid value here";
    v1::EstimatorConfig e;
    const std::string& text = valid_value.at(f.field->name());
    if (f.field->cpp_type() == google::protobuf::FieldDescriptor::CPPTYPE_INT32)
      e.GetReflection()->SetInt32(&e, f.field, std::stoi(text));
    else
      e.GetReflection()->SetDouble(&e, f.field, std::stod(text));
    config::ConfigBuilder by_text;
    by_text.add_override(f.key + "=" + text);
    const config::Settings typed = layered_settings(defaults, e);
    EXPECT_EQ(config::settings_sha256(typed), config::settings_sha256(by_text.build()));
    EXPECT_NE(config::settings_sha256(typed), config::settings_sha256(defaults));
  }
  // m00_max: NaN or negative = no upper cut.
  v1::EstimatorConfig none;
  none.set_m00_max(-1);
  EXPECT_FALSE(layered_settings(defaults, none).fpfs.m00_max.has_value());
}

// The server's defaults are layered as settings, not as their YAML dump: values that a decimal
// dump would round survive, and a preset in the request resets the defaults' fpfs block.
TEST(LayeredSettings, DefaultsKeptExactlyAndAPresetResetsTheirFpfsBlock) {
  config::Settings defaults;
  defaults.fpfs.snr_min = 0.1 + 0.2;
  defaults.observation.mag_zero = 27.1;
  EXPECT_EQ(layered_settings(defaults, v1::EstimatorConfig{}).fpfs.snr_min, 0.1 + 0.2);
  v1::EstimatorConfig e;
  e.add_overrides("preset=paper_table1");
  const config::Settings p = layered_settings(defaults, e);
  EXPECT_EQ(p.fpfs.snr_min, config::fpfs_preset("paper_table1").snr_min);
  EXPECT_EQ(p.observation.mag_zero, 27.1);
}

// What the CLI sends is what the daemon reads: every field of a covariance request and of a
// profile fit request (with inline covariance, a galaxy model and every option set) survives
// to_proto -> from_proto; and a covariance server path is only read through the caller's reader.
TEST(FitConvert, RoundTripsKeepEveryField) {
  cov::CovarianceRequest c;
  c.richness_lo = 20, c.richness_hi = 30;
  c.bins = "edges:10,20,40";
  c.z_source = 1.2, c.z_lens_min = 0.2, c.z_lens_max = 0.3;
  c.variant = "codelike";
  c.n_clusters = 123.5;
  c.mean_bias = 3.25;
  c.counts_z_min = 0.21, c.counts_z_max = 0.29, c.counts_z_shells = 7;
  c.area_deg2 = 1000, c.n_source = 20, c.sigma_gamma = 0.3, c.threads = 2;
  const cov::CovarianceRequest cb = from_proto(to_proto(c));
  EXPECT_EQ(cb.richness_lo, c.richness_lo);
  EXPECT_EQ(cb.richness_hi, c.richness_hi);
  EXPECT_EQ(cb.bins, c.bins);
  EXPECT_EQ(cb.z_source, c.z_source);
  EXPECT_EQ(cb.z_lens_min, c.z_lens_min);
  EXPECT_EQ(cb.z_lens_max, c.z_lens_max);
  EXPECT_EQ(cb.variant, c.variant);
  EXPECT_EQ(cb.n_clusters, c.n_clusters);
  EXPECT_EQ(cb.mean_bias, c.mean_bias);
  EXPECT_EQ(cb.counts_z_min, c.counts_z_min);
  EXPECT_EQ(cb.counts_z_max, c.counts_z_max);
  EXPECT_EQ(cb.counts_z_shells, c.counts_z_shells);
  EXPECT_EQ(cb.area_deg2, c.area_deg2);
  EXPECT_EQ(cb.n_source, c.n_source);
  EXPECT_EQ(cb.sigma_gamma, c.sigma_gamma);
  EXPECT_EQ(cb.threads, c.threads);

  fit::ProfileFitRequest r;
  r.profile_label = "p.csv";
  r.covariance_label = "cov.csv";
  r.data.theta_lo = {10, 20};
  r.data.theta_hi = {20, 40};
  r.data.g_t = {0.05, 0.03};
  r.data.covariance = {1e-4, 1e-6, 1e-6, 2e-4};
  r.z_lens = 0.3, r.z_source = 1.1;
  r.concentration = "fixed:4.25";
  r.relation = "ishiyama21";
  r.model = "galaxies";
  r.galaxy_model = analysis::ProfileModel::from_nodes({10, 20}, {20, 40}, {{{12, 0.5}, {18, 0.5}}, {{30, 1.0}}}, "galaxies");
  r.galaxy_model_label = "p.csv.model";
  r.rmin_arcsec = 15;
  r.constants = "codata";
  r.walkers = 16, r.steps = 700, r.burn = 0, r.thin = 2, r.seed = 9, r.threads = 2;
  r.optimize_only = true;
  const fit::ProfileFitRequest b = from_proto(to_proto(r));
  EXPECT_EQ(b.profile_label, r.profile_label);
  EXPECT_EQ(b.covariance_label, r.covariance_label);
  EXPECT_EQ(b.data.theta_lo, r.data.theta_lo);
  EXPECT_EQ(b.data.theta_hi, r.data.theta_hi);
  EXPECT_EQ(b.data.g_t, r.data.g_t);
  EXPECT_EQ(b.data.covariance, r.data.covariance);
  EXPECT_EQ(b.z_lens, r.z_lens);
  EXPECT_EQ(b.z_source, r.z_source);
  EXPECT_EQ(b.concentration, r.concentration);
  EXPECT_EQ(b.relation, r.relation);
  EXPECT_EQ(b.model, r.model);
  ASSERT_TRUE(b.galaxy_model.has_value());
  EXPECT_EQ(b.galaxy_model->num_bins(), 2u);
  EXPECT_EQ(b.galaxy_model->nodes(0).size(), 2u);
  EXPECT_EQ(b.galaxy_model->nodes(1)[0].theta, 30);
  EXPECT_EQ(b.galaxy_model_label, r.galaxy_model_label);
  EXPECT_EQ(b.rmin_arcsec, r.rmin_arcsec);
  EXPECT_EQ(b.constants, r.constants);
  EXPECT_EQ(b.walkers, r.walkers);
  EXPECT_EQ(b.steps, r.steps);
  EXPECT_EQ(b.burn, r.burn);  // 0 burn-in survives (it is not the default 5000)
  EXPECT_EQ(b.thin, r.thin);
  EXPECT_EQ(b.seed, r.seed);
  EXPECT_EQ(b.threads, r.threads);
  EXPECT_EQ(b.optimize_only, r.optimize_only);

  v1::FitProfileRequest q = to_proto(r);
  q.set_covariance_server_path("/data/cov.csv");
  EXPECT_THROW(from_proto(q), core::Error);
  std::string asked;
  const fit::ProfileFitRequest viaPath = from_proto(q, [&](const std::string& path, std::size_t n) {
    asked = path;
    return std::vector<double>(n * n, 0.5);
  });
  EXPECT_EQ(asked, "/data/cov.csv");
  EXPECT_EQ(viaPath.data.covariance, std::vector<double>(4, 0.5));
}

// A simulation request survives to_proto -> from_proto field for field (cluster and constant
// shear, every option away from its default); the catalogue path goes through the caller's
// resolver and is refused without one.
TEST(SimulateConvert, RoundTripsKeepEveryField) {
  pipeline::SimulationRequest c;
  c.kind = pipeline::SimulationKind::kCluster;
  c.size = 640, c.seed = 77, c.rotation = 1, c.twin = "shape", c.shear_sign = -1;
  c.layout = "hex", c.population = "catalog", c.catalog_path = "/data/cat.fits";
  c.fixed_morphology = "bd", c.fixed_hlr = 0.7, c.fixed_mag = 20.5, c.density = 80, c.spacing = 9;
  c.pixel_centres = true, c.pixel_scale = 0.168, c.psf_fwhm = 0.7, c.psf_beta = 3.1, c.noise_sigma = 0;
  c.noise_image = c.truth = c.psf_image = c.float64 = true;
  c.threads = 2, c.mass = 3e14, c.concentration = 5.5, c.z_lens = 0.3, c.z_source = 1.4;
  c.lens_mode = "xlens-no-kappa", c.halo_x = 1.5, c.halo_y = -2.5;
  c.center_ra = 0.0, c.center_dec = -89.5;  // RA 0 is a position, not "unset"
  std::string asked;
  const pipeline::SimulationRequest b = from_proto(to_proto(c), [&](const v1::ImageSource& s, const std::string&) {
    asked = s.server_path();
    return s.server_path();
  });
  EXPECT_EQ(asked, "/data/cat.fits");
  EXPECT_EQ(b.kind, c.kind);
  EXPECT_EQ(b.size, c.size);
  EXPECT_EQ(b.seed, c.seed);
  EXPECT_EQ(b.rotation, c.rotation);
  EXPECT_EQ(b.twin, c.twin);
  EXPECT_EQ(b.shear_sign, c.shear_sign);
  EXPECT_EQ(b.layout, c.layout);
  EXPECT_EQ(b.population, c.population);
  EXPECT_EQ(b.catalog_path, c.catalog_path);
  EXPECT_EQ(b.fixed_morphology, c.fixed_morphology);
  EXPECT_EQ(b.fixed_hlr, c.fixed_hlr);
  EXPECT_EQ(b.fixed_mag, c.fixed_mag);
  EXPECT_EQ(b.density, c.density);
  EXPECT_EQ(b.spacing, c.spacing);
  EXPECT_EQ(b.pixel_centres, c.pixel_centres);
  EXPECT_EQ(b.pixel_scale, c.pixel_scale);
  EXPECT_EQ(b.psf_fwhm, c.psf_fwhm);
  EXPECT_EQ(b.psf_beta, c.psf_beta);
  EXPECT_EQ(b.noise_sigma, c.noise_sigma);  // 0 (noiseless) is not the default
  EXPECT_TRUE(b.noise_image && b.truth && b.psf_image && b.float64);
  EXPECT_EQ(b.threads, c.threads);
  EXPECT_EQ(b.mass, c.mass);
  EXPECT_EQ(b.concentration, c.concentration);
  EXPECT_EQ(b.z_lens, c.z_lens);
  EXPECT_EQ(b.z_source, c.z_source);
  EXPECT_EQ(b.lens_mode, c.lens_mode);
  EXPECT_EQ(b.halo_x, c.halo_x);
  EXPECT_EQ(b.halo_y, c.halo_y);
  EXPECT_EQ(b.center_ra, c.center_ra);
  EXPECT_EQ(b.center_dec, c.center_dec);
  EXPECT_THROW(from_proto(to_proto(c)), core::Error);  // a catalogue without a resolver

  pipeline::SimulationRequest k;
  k.kind = pipeline::SimulationKind::kConstantShear;
  k.size = 512, k.g = 0.05, k.component = 2, k.sign = "-", k.kappa = 0.1;
  const pipeline::SimulationRequest kb = from_proto(to_proto(k));
  EXPECT_EQ(kb.kind, k.kind);
  EXPECT_EQ(kb.size, k.size);
  EXPECT_EQ(kb.g, k.g);
  EXPECT_EQ(kb.component, k.component);
  EXPECT_EQ(kb.sign, k.sign);
  EXPECT_EQ(kb.kappa, k.kappa);
  // A request without a centre (older clients) simulates at the default.
  v1::SimulateFieldRequest no_center = to_proto(k);
  no_center.mutable_field()->clear_center();
  const pipeline::SimulationRequest nb = from_proto(no_center);
  EXPECT_EQ(nb.center_ra, pipeline::kDefaultSimulationRa);
  EXPECT_EQ(nb.center_dec, pipeline::kDefaultSimulationDec);
}

}  // namespace
}  // namespace anacal::proto_convert
