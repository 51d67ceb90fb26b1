// proto <-> core conversions shared by the CLI and the daemon (proto/convert): round trips keep
// every field, unknown enum values are refused naming the field, every FpfsSettings field and
// EstimatorConfig scalar maps to its settings key, and the deprecated FPFS fields (EstimatorConfig
// 1-14, ValidationFpfsSettings) give what the FpfsSettings message gives.
#include <gtest/gtest.h>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/proto_convert/estimator.h"
#include "anacal/proto_convert/fit.h"
#include "anacal/proto_convert/fpfs_settings.h"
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

// What a client before FpfsSettings sent: the settings as a ValidationFpfsSettings in `fpfs`.
v1::ValidationFpfsSettings old_fpfs_message(const config::FpfsSettings& s) {
  v1::ValidationFpfsSettings p;
  p.set_preset(s.preset);
  p.set_npix(s.npix);
  p.set_kmax_thres(s.kmax_thres);
  p.set_bound(s.bound);
  p.set_sigma_shapelets(s.sigma_shapelets);
  p.set_sigma_shapelets1(s.sigma_shapelets1);
  p.set_sigma_shapelets2(s.sigma_shapelets2);
  p.set_pthres(s.pthres);
  p.set_fthres(s.fthres);
  p.set_omega_r2(s.omega_r2);
  p.set_r2_min(s.r2_min);
  p.set_omega_v(s.omega_v);
  p.set_v_min(s.v_min);
  p.set_snr_min(s.snr_min);
  p.set_c0(s.c0);
  if (s.m00_max) p.set_m00_max(*s.m00_max);
  p.set_threshold_units(s.threshold_units == config::ThresholdUnits::kSigma ? v1::VALIDATION_THRESHOLD_UNITS_SIGMA
                                                                             : v1::VALIDATION_THRESHOLD_UNITS_ABSOLUTE);
  return p;
}

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
template <class Config>
Config with_old_fpfs(Config p, const config::FpfsSettings& s) {
  p.clear_fpfs_settings();
  *p.mutable_fpfs() = old_fpfs_message(s);
  return p;
}
template <class Config>
Config with_both(Config p, const config::FpfsSettings& s) {
  *p.mutable_fpfs() = old_fpfs_message(s);
  return p;
}
#pragma GCC diagnostic pop

void expect_invalid_naming(const std::function<void()>& call, const std::string& name) {
  try {
    call();
    ADD_FAILURE() << "accepted; expected an error naming " << name;
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

// Compatibility (issue 14): a validation config whose estimator comes in the deprecated
// ValidationFpfsSettings gives the configuration, and so the results-file fingerprint, that
// fpfs_settings gives (paper_table1 with m00_max off and an extra kernel; anacal071 with the cut);
// exactly one of the two fields must be given.
TEST(ValidationConvert, DeprecatedFpfsMessageGivesTheFingerprintOfFpfsSettings) {
  config::FpfsSettings paper = config::fpfs_preset("paper_table1");
  paper.m00_max = std::nullopt;
  paper.sigma_shapelets1 = 0.7;
  paper.snr_min = 0.1 + 0.2;
  for (const config::FpfsSettings& fpfs : {paper, config::fpfs_preset("anacal071")}) {
    SCOPED_TRACE(fpfs.preset);
    validation::ConstantShearConfig c = tiny_constant_shear(2);
    c.fpfs = fpfs;
    const v1::ConstantShearValidationConfig p = proto_convert::to_proto(c);
    EXPECT_TRUE(p.has_fpfs_settings());
    const std::string want = validation::fingerprint(c);
    EXPECT_EQ(validation::fingerprint(proto_convert::from_proto(p)), want);
    EXPECT_EQ(validation::fingerprint(proto_convert::from_proto(with_old_fpfs(p, fpfs))), want);

    validation::ClusterValidationConfig k = tiny_cluster(2);
    k.fpfs = fpfs;
    const v1::ClusterValidationConfig kp = proto_convert::to_proto(k);
    const std::string kwant = validation::cluster_fingerprint(k);
    EXPECT_EQ(validation::cluster_fingerprint(proto_convert::from_proto(kp)), kwant);
    EXPECT_EQ(validation::cluster_fingerprint(proto_convert::from_proto(with_old_fpfs(kp, fpfs))), kwant);
    const config::FpfsSettings back = proto_convert::from_proto(with_old_fpfs(kp, fpfs)).fpfs;
    EXPECT_EQ(back.m00_max, fpfs.m00_max);
    EXPECT_EQ(back.snr_min, fpfs.snr_min);

    expect_invalid_naming([&] { proto_convert::from_proto(with_both(p, fpfs)); }, "config.fpfs_settings");
    expect_invalid_naming([&] { proto_convert::from_proto(with_both(kp, fpfs)); }, "config.fpfs and");
    v1::ClusterValidationConfig neither = kp;
    neither.clear_fpfs_settings();
    expect_invalid_naming([&] { proto_convert::from_proto(neither); }, "config.fpfs_settings: missing");
  }
  // The old message's own checks: an unknown preset name and an unspecified unit, each named.
  v1::ConstantShearValidationConfig p = proto_convert::to_proto(tiny_constant_shear(2));
  v1::ValidationFpfsSettings old = old_fpfs_message(config::FpfsSettings{});
  old.set_preset("nope");
  expect_invalid_naming([&] { proto_convert::from_proto(old, "config.fpfs"); }, "config.fpfs.preset");
  old = old_fpfs_message(config::FpfsSettings{});
  old.set_threshold_units(v1::VALIDATION_THRESHOLD_UNITS_UNSPECIFIED);
  expect_invalid_naming([&] { proto_convert::from_proto(old, "config.fpfs"); }, "config.fpfs.threshold_units");
  // fpfs_settings applies over the built-in defaults: unset fields are anacal071's.
  p.clear_fpfs_settings();
  p.mutable_fpfs_settings()->set_snr_min(9);
  const validation::ConstantShearConfig partial = proto_convert::from_proto(p);
  EXPECT_EQ(partial.fpfs.snr_min, 9);
  EXPECT_EQ(partial.fpfs.c0, config::FpfsSettings{}.c0);
}

// A valid value, away from the anacal071 defaults, for every FpfsSettings field (settings text).
const std::map<std::string, std::string>& fpfs_valid_values() {
  static const std::map<std::string, std::string> values = {
      {"preset", "paper_table1"}, {"npix", "48"},           {"kmax_thres", "1e-10"},     {"bound", "30"},
      {"sigma_shapelets", "0.45"}, {"sigma_shapelets1", "0.6"}, {"sigma_shapelets2", "0.7"}, {"pthres", "0.1"},
      {"fthres", "7.5"},          {"omega_r2", "4.1"},     {"r2_min", "0.06"},          {"omega_v", "0.8"},
      {"v_min", "0.4"},           {"snr_min", "6.5"},      {"c0", "7.1"},               {"m00_max", "400"},
      {"threshold_units", "sigma"}};
  return values;
}

// Sets field `f` of `m` to the settings text `text` (an enum through enum_setting_text).
void set_from_text(google::protobuf::Message& m, const google::protobuf::FieldDescriptor* f, const std::string& text) {
  const google::protobuf::Reflection& r = *m.GetReflection();
  switch (f->cpp_type()) {
    case google::protobuf::FieldDescriptor::CPPTYPE_INT32: r.SetInt32(&m, f, std::stoi(text)); break;
    case google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE: r.SetDouble(&m, f, std::stod(text)); break;
    case google::protobuf::FieldDescriptor::CPPTYPE_ENUM:
      for (int i = 0; i < f->enum_type()->value_count(); ++i)
        if (enum_setting_text(*f->enum_type()->value(i)) == text) r.SetEnumValue(&m, f, f->enum_type()->value(i)->number());
      ASSERT_TRUE(r.HasField(m, f)) << f->name() << ": no enum value for " << text;
      break;
    default: FAIL() << f->name() << ": a type this test lacks";
  }
}

std::string sha_of(const config::FpfsSettings& s) { return config::settings_sha256(config::Settings{s, {}}); }

// FpfsSettings <-> the fpfs block of the settings, by reflection both ways: every field maps to
// exactly one settings key, every key of the fpfs block (`preset`, fpfs.*) has a field, every enum
// value has its settings text, and each field set alone equals the same value given as a --set and
// differs from the defaults (so no setting can be forgotten on either side, or silently dropped).
TEST(FpfsSettingsFields, EveryFieldMapsToOneKeyAndEveryFpfsKeyHasAField) {
  const google::protobuf::Descriptor& d = *v1::FpfsSettings::descriptor();
  ASSERT_EQ(fpfs_settings_fields().size(), static_cast<std::size_t>(d.field_count()));
  std::vector<std::string> fpfs_keys, mapped;
  for (const std::string& k : config::known_keys())
    if (k == "preset" || k.starts_with("fpfs.")) fpfs_keys.push_back(k);
  for (const FpfsSettingsField& f : fpfs_settings_fields()) mapped.push_back(f.key);
  std::sort(fpfs_keys.begin(), fpfs_keys.end());
  std::sort(mapped.begin(), mapped.end());
  EXPECT_EQ(mapped, fpfs_keys) << "a key of the fpfs block without an FpfsSettings field, or a key mapped twice";

  for (int i = 0; i < d.field_count(); ++i) {
    const google::protobuf::FieldDescriptor* f = d.field(i);
    EXPECT_TRUE(f->has_presence()) << f->name() << ": every FpfsSettings field is optional";
    if (const google::protobuf::EnumDescriptor* e = f->enum_type()) {
      for (int j = 0; j < e->value_count(); ++j) {
        EXPECT_EQ(enum_setting_text(*e->value(j)).empty(), e->value(j)->number() == 0)
            << e->value(j)->name() << ": needs its settings text in enum_texts()";
      }
    }
  }
  for (const std::string& name : config::preset_names()) {
    v1::FpfsSettings m;
    m.set_preset(to_proto(config::fpfs_preset(name)).preset());
    EXPECT_EQ(fpfs_settings_over(config::FpfsSettings{}, m, "m").preset, name);
  }

  for (const FpfsSettingsField& f : fpfs_settings_fields()) {
    SCOPED_TRACE(f.field->name());
    ASSERT_TRUE(fpfs_valid_values().count(f.field->name())) << "a new FpfsSettings field: add a valid value here";
    const std::string& text = fpfs_valid_values().at(f.field->name());
    v1::FpfsSettings m;
    set_from_text(m, f.field, text);
    config::ConfigBuilder by_text;
    by_text.add_override(f.key + "=" + text);
    const config::FpfsSettings typed = fpfs_settings_over(config::FpfsSettings{}, m, "m");
    EXPECT_EQ(sha_of(typed), config::settings_sha256(by_text.build()));
    EXPECT_NE(sha_of(typed), sha_of(config::FpfsSettings{}));
  }
  // m00_max: NaN or negative = no upper cut; an enum value outside the enum names the field.
  v1::FpfsSettings none;
  none.set_m00_max(-1);
  EXPECT_FALSE(fpfs_settings_over(config::FpfsSettings{}, none, "m").m00_max.has_value());
  none.set_m00_max(std::nan(""));
  EXPECT_FALSE(fpfs_settings_over(config::FpfsSettings{}, none, "m").m00_max.has_value());
  v1::FpfsSettings bad;
  bad.set_threshold_units(static_cast<v1::FpfsThresholdUnits>(7));
  try {
    fpfs_settings_over(config::FpfsSettings{}, bad, "config.fpfs_settings");
    ADD_FAILURE() << "an unknown threshold_units value was accepted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("config.fpfs_settings.threshold_units"), std::string::npos) << e.what();
  }
  // Out of range: --set's check and message, naming the field.
  v1::FpfsSettings negative;
  negative.set_snr_min(-3);
  try {
    fpfs_settings_over(config::FpfsSettings{}, negative, "config.fpfs_settings");
    ADD_FAILURE() << "snr_min = -3 was accepted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("config.fpfs_settings.snr_min"), std::string::npos) << e.what();
  }
}

// to_proto sets every field, and applying it over any base gives the settings back: both presets,
// m00_max set and unset, each value moved off the preset's; the base is the other preset with
// every value changed as well, so a field to_proto forgot would show.
TEST(FpfsSettingsConvert, ToProtoThenApplyIsTheIdentity) {
  for (const std::string& name : config::preset_names()) {
    for (const std::optional<double> m00_max : {std::optional<double>(), std::optional<double>(321.5)}) {
      SCOPED_TRACE(name + (m00_max ? " m00_max set" : " m00_max none"));
      config::FpfsSettings s = config::fpfs_preset(name);
      s.npix += 2, s.bound += 1, s.kmax_thres *= 2, s.sigma_shapelets *= 0.9, s.sigma_shapelets1 = 0.6;
      s.sigma_shapelets2 = 0.7, s.pthres += 0.01, s.fthres += 0.5, s.omega_r2 *= 1.1, s.r2_min *= 0.5;
      s.omega_v *= 1.1, s.v_min *= 0.9, s.snr_min += 0.1 + 0.2, s.c0 *= 1.3, s.m00_max = m00_max;
      const v1::FpfsSettings m = to_proto(s);
      const google::protobuf::Descriptor& d = *v1::FpfsSettings::descriptor();
      for (int i = 0; i < d.field_count(); ++i)
        EXPECT_TRUE(m.GetReflection()->HasField(m, d.field(i))) << d.field(i)->name() << " not set by to_proto";
      config::FpfsSettings base = config::fpfs_preset(name == "anacal071" ? "paper_table1" : "anacal071");
      base.npix = 96, base.bound = 40, base.sigma_shapelets1 = 0.3, base.sigma_shapelets2 = 0.35, base.m00_max = 10;
      base.threshold_units = s.threshold_units == config::ThresholdUnits::kSigma ? config::ThresholdUnits::kAbsolute
                                                                                  : config::ThresholdUnits::kSigma;
      const config::FpfsSettings back = fpfs_settings_over(base, m, "m");
      EXPECT_EQ(sha_of(back), sha_of(s));
      EXPECT_EQ(back.preset, s.preset);
      EXPECT_EQ(back.snr_min, s.snr_min);  // exactly, not through a decimal dump
      EXPECT_EQ(back.m00_max, s.m00_max);
      EXPECT_EQ(back.threshold_units, s.threshold_units);
    }
  }
}

// Every EstimatorConfig field is one of: yaml/overrides, the fpfs message, a deprecated flat FPFS
// field (named as, and typed like, its FpfsSettings field), or an observation scalar that reaches
// the settings key of its name (each set alone equals the same --set and differs from the defaults).
TEST(EstimatorFields, EveryFieldIsFpfsDeprecatedOrMapsToItsSettingsKey) {
  const std::map<std::string, std::string> valid_value = {
      {"mag_zero", "27"}, {"noise_variance", "0.3"}, {"pixel_scale", "0.168"}};
  const google::protobuf::Descriptor& d = *v1::EstimatorConfig::descriptor();
  std::size_t observation_fields = 0;
  for (int i = 0; i < d.field_count(); ++i) {
    const google::protobuf::FieldDescriptor* f = d.field(i);
    SCOPED_TRACE(f->name());
    if (f->is_repeated()) continue;
    if (f->message_type()) {
      EXPECT_EQ(f->message_type(), v1::FpfsSettings::descriptor());
      continue;
    }
    const google::protobuf::FieldDescriptor* same = v1::FpfsSettings::descriptor()->FindFieldByName(f->name());
    EXPECT_EQ(f->options().deprecated(), same != nullptr) << "exactly the flat FPFS fields are deprecated";
    if (same) {
      EXPECT_EQ(same->cpp_type(), f->cpp_type());
      EXPECT_LE(f->number(), 14) << "no new flat FPFS field: add it to FpfsSettings only";
    } else {
      ++observation_fields;
    }
  }
  ASSERT_EQ(estimator_fields().size(), observation_fields);
  const config::Settings defaults;
  for (const EstimatorField& f : estimator_fields()) {
    SCOPED_TRACE(f.field->name());
    ASSERT_TRUE(valid_value.count(f.field->name())) << "a new EstimatorConfig field: add a valid value here";
    v1::EstimatorConfig e;
    const std::string& text = valid_value.at(f.field->name());
    set_from_text(e, f.field, text);
    config::ConfigBuilder by_text;
    by_text.add_override(f.key + "=" + text);
    const config::Settings typed = layered_settings(defaults, e);
    EXPECT_EQ(config::settings_sha256(typed), config::settings_sha256(by_text.build()));
    EXPECT_NE(config::settings_sha256(typed), config::settings_sha256(defaults));
  }
}

// Compatibility (issue 14: field numbers and the API stay): a request with the deprecated flat
// FPFS fields gives the settings, and settings_sha256, the fpfs message gives for the same values;
// a setting given both ways with equal values is fine, with different values INVALID_ARGUMENT
// naming both fields.
TEST(EstimatorFields, DeprecatedFlatFieldsGiveTheSettingsOfTheFpfsMessage) {
  const config::Settings defaults;
  v1::EstimatorConfig flat, typed, both;
  for (const FpfsSettingsField& f : fpfs_settings_fields()) {
    const google::protobuf::FieldDescriptor* old = v1::EstimatorConfig::descriptor()->FindFieldByName(f.field->name());
    const std::string& text = fpfs_valid_values().at(f.field->name());
    set_from_text(*typed.mutable_fpfs(), f.field, text);
    set_from_text(*both.mutable_fpfs(), f.field, text);
    if (old) {
      set_from_text(flat, old, text);
      set_from_text(both, old, text);
    } else {
      set_from_text(*flat.mutable_fpfs(), f.field, text);  // sigma_shapelets1/2, threshold_units: no flat field
    }
  }
  EXPECT_EQ(deprecated_fpfs_fields(flat).preset(), v1::ESTIMATOR_PRESET_PAPER_TABLE1);
  EXPECT_EQ(deprecated_fpfs_fields(flat).snr_min(), 6.5);
  const std::string sha = config::settings_sha256(layered_settings(defaults, typed));
  EXPECT_EQ(config::settings_sha256(layered_settings(defaults, flat)), sha);
  EXPECT_EQ(config::settings_sha256(layered_settings(defaults, both)), sha);
  EXPECT_EQ(layered_settings(defaults, flat).fpfs.snr_min, 6.5);

  auto refused = [&](const v1::EstimatorConfig& e, const std::string& flat_name) {
    try {
      layered_settings(defaults, e);
      ADD_FAILURE() << flat_name << " given two ways with different values was accepted";
    } catch (const core::Error& err) {
      EXPECT_EQ(err.code(), core::ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(err.what()).find("estimator." + flat_name + " ="), std::string::npos) << err.what();
      EXPECT_NE(std::string(err.what()).find("estimator.fpfs." + flat_name), std::string::npos) << err.what();
    }
  };
  v1::EstimatorConfig conflict = both;
  conflict.mutable_fpfs()->set_snr_min(12);
  refused(conflict, "snr_min");
  conflict = both;
  conflict.mutable_fpfs()->set_preset(v1::ESTIMATOR_PRESET_ANACAL_071);
  refused(conflict, "preset");
  // m00_max: -1 and NaN both say "no cut", so they agree.
  v1::EstimatorConfig no_cut;
  set_from_text(no_cut, v1::EstimatorConfig::descriptor()->FindFieldByName("m00_max"), "-1");
  no_cut.mutable_fpfs()->set_m00_max(std::nan(""));
  EXPECT_FALSE(layered_settings(defaults, no_cut).fpfs.m00_max.has_value());
  // The fpfs message's preset still resets the defaults' fpfs block, under yaml and overrides.
  v1::EstimatorConfig preset;
  preset.add_overrides("snr_min=9");
  preset.mutable_fpfs()->set_preset(v1::ESTIMATOR_PRESET_PAPER_TABLE1);
  config::Settings changed;
  changed.fpfs.c0 = 1.5;
  const config::Settings p = layered_settings(changed, preset);
  EXPECT_EQ(p.fpfs.c0, config::fpfs_preset("paper_table1").c0);
  EXPECT_EQ(p.fpfs.snr_min, 9);  // a preset resets first, then every other key applies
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
  c.render_fft = "compact", c.noise_generator = "boxmuller";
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
  EXPECT_EQ(b.render_fft, "compact");
  EXPECT_EQ(b.noise_generator, "boxmuller");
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
  // Unset speed options (older clients) are the exact defaults; unknown values are refused.
  EXPECT_EQ(nb.render_fft, "galsim");
  EXPECT_EQ(nb.noise_generator, "polar");
  v1::SimulateFieldRequest bad = to_proto(k);
  bad.mutable_field()->set_render_fft(static_cast<v1::RenderFft>(7));
  EXPECT_THROW(from_proto(bad), core::Error);
  bad = to_proto(k);
  bad.mutable_field()->set_noise_generator(static_cast<v1::NoiseGenerator>(9));
  EXPECT_THROW(from_proto(bad), core::Error);
}

}  // namespace
}  // namespace anacal::proto_convert
