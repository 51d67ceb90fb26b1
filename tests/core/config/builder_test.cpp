// Loading settings from YAML and --set overrides, and every kind of error.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "anacal/config/config_builder.h"
#include "config_test_util.h"

namespace anacal::config {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::build_from;
using testing::error_message;
using testing::invalid_set;
using testing::invalid_yaml;

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("anacal_config_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    auto path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  std::filesystem::path dir_;
};

TEST(Loading, NestedYamlSetsEveryKind) {
  const Settings s = build_from(R"(
fpfs:
  npix: 48
  kmax_thres: 1e-10
  snr_min: 10
  m00_max: none
  threshold_units: sigma
observation:
  pixel_scale: 0.168
  mag_zero: 27
  noise_variance: 0.3549
  psf:
    model: image
    file: "psf: i-band.fits"
    hdu: 1
)");
  EXPECT_EQ(s.fpfs.npix, 48);
  EXPECT_EQ(s.fpfs.kmax_thres, 1e-10);
  EXPECT_EQ(s.fpfs.snr_min, 10.0);
  EXPECT_FALSE(s.fpfs.m00_max.has_value());
  EXPECT_EQ(s.fpfs.threshold_units, ThresholdUnits::kSigma);
  EXPECT_EQ(s.observation.pixel_scale, 0.168);
  EXPECT_EQ(s.observation.mag_zero, 27.0);
  EXPECT_EQ(s.observation.noise_variance, 0.3549);
  EXPECT_EQ(s.observation.psf.model, "image");
  EXPECT_EQ(s.observation.psf.file, "psf: i-band.fits");
  EXPECT_EQ(s.observation.psf.hdu, "1");
  EXPECT_EQ(s.fpfs.c0, 8.4);  // untouched keys keep their defaults
}

TEST(Loading, DottedKeysInYamlAndEmptySections) {
  const Settings s = build_from("fpfs.c0: 5\nobservation.psf:\n  fwhm: 0.7\nobservation:\n");
  EXPECT_EQ(s.fpfs.c0, 5.0);
  EXPECT_EQ(s.observation.psf.fwhm, 0.7);
}

TEST(Loading, EmptyTextAndCommentsOnlyGiveDefaults) {
  EXPECT_EQ(dump_yaml(build_from("# nothing\n"), false), dump_yaml(Settings{}, false));
  EXPECT_EQ(dump_yaml(build_from("---\n"), false), dump_yaml(Settings{}, false));
}

TEST(Loading, PresetSwitchesTheFpfsBlock) {
  const Settings s = build_from("preset: paper_table1\n");
  EXPECT_EQ(s.fpfs.preset, "paper_table1");
  EXPECT_EQ(s.fpfs.threshold_units, ThresholdUnits::kSigma);
  EXPECT_EQ(s.fpfs.c0, 4.0);
  EXPECT_EQ(s.fpfs.omega_r2, 1.6);
  EXPECT_EQ(s.fpfs.v_min, 0.8);
  EXPECT_EQ(s.fpfs.omega_v, 1.6);
  EXPECT_EQ(s.fpfs.snr_min, 12.0);
}

TEST(Loading, PresetAppliesFirstWhereverItIsGiven) {
  // The preset resets the fpfs block before any key, even a key written above it.
  const Settings s = build_from("fpfs:\n  c0: 5\npreset: paper_table1\n");
  EXPECT_EQ(s.fpfs.c0, 5.0);
  EXPECT_EQ(s.fpfs.omega_r2, 1.6);
  // The last preset wins; explicit keys from every source still apply.
  const Settings t = build_from("fpfs:\n  c0: 5\npreset: paper_table1\n", {"preset=anacal071"});
  EXPECT_EQ(t.fpfs.preset, "anacal071");
  EXPECT_EQ(t.fpfs.c0, 5.0);
  EXPECT_EQ(t.fpfs.omega_r2, 4.8);
  EXPECT_EQ(t.fpfs.threshold_units, ThresholdUnits::kAbsolute);
}

TEST(Loading, PresetDoesNotTouchTheObservation) {
  const Settings s = build_from("observation:\n  mag_zero: 27\n", {"preset=paper_table1"});
  EXPECT_EQ(s.observation.mag_zero, 27.0);
}

TEST_F(TempDir, LaterSourcesOverrideEarlierOnes) {
  const std::string first = write("first.yaml", "fpfs:\n  c0: 5\n  snr_min: 10\nobservation:\n  mag_zero: 27\n");
  const std::string second = write("second.yaml", "fpfs:\n  c0: 6\n");
  ConfigBuilder builder;
  builder.add_yaml_file(first);
  builder.add_yaml_file(second);
  Settings s = builder.build();
  EXPECT_EQ(s.fpfs.c0, 6.0);
  EXPECT_EQ(s.fpfs.snr_min, 10.0);
  EXPECT_EQ(s.observation.mag_zero, 27.0);
  builder.add_override("c0=7");
  builder.add_override("fpfs.c0=7.5");
  s = builder.build();
  EXPECT_EQ(s.fpfs.c0, 7.5);
  EXPECT_EQ(s.fpfs.snr_min, 10.0);
}

TEST_F(TempDir, PresetInAFileThenASingleKeyFromSet) {
  const std::string path = write("paper.yaml", "preset: paper_table1\n");
  ConfigBuilder builder;
  builder.add_yaml_file(path);
  builder.add_override("snr_min=10");
  const Settings s = builder.build();
  EXPECT_EQ(s.fpfs.preset, "paper_table1");
  EXPECT_EQ(s.fpfs.snr_min, 10.0);
  EXPECT_EQ(s.fpfs.c0, 4.0);
  EXPECT_EQ(s.fpfs.threshold_units, ThresholdUnits::kSigma);
}

TEST(Overrides, BareAndPartlyDottedKeys) {
  const Settings s = build_from("", {"snr_min=10", "fwhm=0.9", "pixel_scale=0.2", "psf.beta=3", "model=gaussian",
                                     " noise_variance = 0.25 ", "hdu=PSF"});
  EXPECT_EQ(s.fpfs.snr_min, 10.0);
  EXPECT_EQ(s.observation.psf.fwhm, 0.9);
  EXPECT_EQ(s.observation.pixel_scale, 0.2);
  EXPECT_EQ(s.observation.psf.beta, 3.0);
  EXPECT_EQ(s.observation.psf.model, "gaussian");
  EXPECT_EQ(s.observation.noise_variance, 0.25);
  EXPECT_EQ(s.observation.psf.hdu, "PSF");
}

TEST(Overrides, ValuesAreYamlScalars) {
  Settings s = build_from("observation:\n  pixel_scale: 0.2\n",
                          {"kmax_thres=1e-12", "m00_max=null", "pixel_scale=~", "c0=+3", "file='a b.fits'"});
  EXPECT_EQ(s.fpfs.kmax_thres, 1e-12);
  EXPECT_FALSE(s.fpfs.m00_max.has_value());
  EXPECT_FALSE(s.observation.pixel_scale.has_value());
  EXPECT_EQ(s.fpfs.c0, 3.0);
  EXPECT_EQ(s.observation.psf.file, "a b.fits");
  s = build_from("", {"m00_max=None", "noise_variance=none"});
  EXPECT_FALSE(s.fpfs.m00_max.has_value());
  EXPECT_FALSE(s.observation.noise_variance.has_value());
  s = build_from("fpfs:\n  m00_max: ~\n", {"m00_max=250"});
  EXPECT_EQ(s.fpfs.m00_max, 250.0);
}

TEST(Errors, UnknownYamlKeySuggestsTheClosestKnownKey) {
  const std::string message = invalid_yaml("fpfs:\n  npix: 64\n  snr_mn: 3\n");
  EXPECT_THAT(message, HasSubstr("unknown key \"fpfs.snr_mn\""));
  EXPECT_THAT(message, HasSubstr("bad.yaml:3"));
  EXPECT_THAT(message, HasSubstr("did you mean \"fpfs.snr_min\"?"));
}

TEST(Errors, BareKeysAtTheTopOfYamlPointToTheirSection) {
  const std::string message = invalid_yaml("# comment\nsnr_min: 3\n");
  EXPECT_THAT(message, HasSubstr("unknown key \"snr_min\" (bad.yaml:2)"));
  EXPECT_THAT(message, HasSubstr("did you mean \"fpfs.snr_min\"?"));
  EXPECT_THAT(invalid_yaml("fpfs:\n  preset: anacal071\n"), HasSubstr("did you mean \"preset\"?"));
  EXPECT_THAT(invalid_yaml("obsrvation:\n  mag_zero: 27\n"), HasSubstr("did you mean \"observation\"?"));
}

TEST(Errors, UnknownKeyWithoutCloseMatchListsTheSection) {
  const std::string message = invalid_yaml("fpfs:\n  zzzzzz: 1\n");
  EXPECT_THAT(message, HasSubstr("unknown key \"fpfs.zzzzzz\" (bad.yaml:2)"));
  EXPECT_THAT(message, HasSubstr("known keys under fpfs: npix, kmax_thres"));
  EXPECT_THAT(message, Not(HasSubstr("did you mean")));
  EXPECT_THAT(invalid_yaml("colour: red\n"), HasSubstr("known keys at the top level: preset, fpfs, observation"));
}

TEST(Errors, UnknownSetKey) {
  std::string message = invalid_set("fwhn=1");
  EXPECT_THAT(message, HasSubstr("unknown key \"fwhn\" (--set fwhn=1)"));
  EXPECT_THAT(message, HasSubstr("did you mean \"observation.psf.fwhm\"?"));
  message = invalid_set("fpfs.sigma_shapelets3=1");
  EXPECT_THAT(message, HasSubstr("\"fpfs.sigma_shapelets1\" or \"fpfs.sigma_shapelets2\""));
  message = invalid_set("colour=red");
  EXPECT_THAT(message, AllOf(HasSubstr("\"colour\""), HasSubstr("--set colour=red"), Not(HasSubstr("did you mean"))));
  EXPECT_THAT(invalid_set("observation=1"), HasSubstr("is a section"));
}

TEST(Errors, BadSetSyntaxExplainsKeyEqualsValue) {
  for (const char* bad : {"snr_min", "=10", "  =3", ""}) {
    const std::string message = invalid_set(bad);
    EXPECT_THAT(message, HasSubstr("--set expects key=value")) << bad;
    EXPECT_THAT(message, HasSubstr("--set snr_min=10")) << bad;
  }
  EXPECT_THAT(invalid_set("file=[a"), HasSubstr("not a valid YAML scalar"));
  EXPECT_THAT(invalid_set("file=[a, b]"), HasSubstr("got a list"));
  EXPECT_THAT(invalid_set("c0={a: 1}"), HasSubstr("got a map"));
}

TEST(Errors, WrongTypesNameTheKeyAndTheLine) {
  std::string message = invalid_yaml("fpfs:\n  c0: abc\n");
  EXPECT_THAT(message, AllOf(HasSubstr("fpfs.c0 (bad.yaml:2)"), HasSubstr("expects a number, got abc")));
  message = invalid_yaml("fpfs:\n  c0: \"8.4\"\n");
  EXPECT_THAT(message, AllOf(HasSubstr("fpfs.c0"), HasSubstr("the string \"8.4\"")));
  message = invalid_yaml("fpfs:\n  c0:\n    a: 1\n");
  EXPECT_THAT(message, AllOf(HasSubstr("fpfs.c0 (bad.yaml:2)"), HasSubstr("got a map")));
  message = invalid_yaml("observation:\n  mag_zero: [30]\n");
  EXPECT_THAT(message, AllOf(HasSubstr("observation.mag_zero"), HasSubstr("got a list")));
  message = invalid_yaml("fpfs:\n  npix: 64.5\n");
  EXPECT_THAT(message, AllOf(HasSubstr("fpfs.npix"), HasSubstr("expects an integer")));
  message = invalid_yaml("fpfs: 3\n");
  EXPECT_THAT(message, AllOf(HasSubstr("fpfs (bad.yaml:1) is a section"), HasSubstr("npix")));
  message = invalid_yaml("- 1\n- 2\n");
  EXPECT_THAT(message, HasSubstr("top level must be a map"));
  EXPECT_THAT(invalid_set("npix=sixty"), AllOf(HasSubstr("fpfs.npix (--set npix=sixty)"), HasSubstr("integer")));
  EXPECT_THAT(invalid_set("c0=true"), HasSubstr("expects a number, got true"));
  EXPECT_THAT(invalid_set("c0="), HasSubstr("requires a number, got null"));
  EXPECT_THAT(invalid_set("m00_max=big"), AllOf(HasSubstr("fpfs.m00_max"), HasSubstr("expects a number or null / none, got big")));
  EXPECT_THAT(invalid_set("threshold_units=flux"), HasSubstr("must be one of absolute, sigma, got flux"));
  EXPECT_THAT(invalid_set("model=airy"), HasSubstr("must be one of moffat, gaussian, image, got airy"));
  EXPECT_THAT(invalid_set("preset=paper"), AllOf(HasSubstr("preset (--set preset=paper)"), HasSubstr("paper_table1")));
}

TEST(Errors, NonFiniteNumbersAreRejected) {
  for (const char* value : {".inf", "-.inf", ".nan", "nan", "inf", "1e999"}) {
    const std::string message = invalid_set(std::string("c0=") + value);
    EXPECT_THAT(message, HasSubstr("fpfs.c0")) << value;
    EXPECT_THAT(message, ::testing::AnyOf(HasSubstr("finite"), HasSubstr("not representable"))) << value;
  }
  EXPECT_THAT(invalid_set("sigma_shapelets1=.nan"), HasSubstr("finite"));
}

TEST(Errors, OutOfRangeValuesNameKeyOriginAndAllowedRange) {
  struct Case {
    const char* set;
    const char* expected;
  };
  const Case cases[] = {
      {"npix=63", "fpfs.npix = 63 (--set npix=63): must be an even integer in [16, 512]"},
      {"npix=8", "fpfs.npix = 8"},
      {"npix=1024", "fpfs.npix = 1024"},
      {"bound=-1", "fpfs.bound = -1 (--set bound=-1): must be an integer >= 0"},
      {"kmax_thres=1", "fpfs.kmax_thres = 1 (--set kmax_thres=1): must be in (0, 1)"},
      {"kmax_thres=0", "fpfs.kmax_thres = 0"},
      {"sigma_shapelets=0", "fpfs.sigma_shapelets = 0 (--set sigma_shapelets=0): must be > 0"},
      {"pthres=0.05", "fpfs.pthres = 0.05 (--set pthres=0.05): must be in [0.06, 1)"},
      {"pthres=1", "fpfs.pthres = 1"},
      {"fthres=0", "fpfs.fthres = 0 (--set fthres=0): must be > 0"},
      {"omega_r2=-1", "fpfs.omega_r2 = -1"},
      {"r2_min=1.5", "fpfs.r2_min = 1.5 (--set r2_min=1.5): must be in [0, 1]"},
      {"omega_v=0", "fpfs.omega_v = 0"},
      {"v_min=-0.1", "fpfs.v_min = -0.1 (--set v_min=-0.1): must be >= 0"},
      {"snr_min=-1", "fpfs.snr_min = -1"},
      {"c0=0", "fpfs.c0 = 0 (--set c0=0): must be > 0"},
      {"m00_max=0", "fpfs.m00_max = 0 (--set m00_max=0): must be > 0, or null / none"},
      {"pixel_scale=20", "observation.pixel_scale = 20 (--set pixel_scale=20): must be in (0, 10)"},
      {"pixel_scale=0", "observation.pixel_scale = 0"},
      {"mag_zero=60", "observation.mag_zero = 60 (--set mag_zero=60): must be in (0, 50)"},
      {"mag_zero=0", "observation.mag_zero = 0"},
      {"noise_variance=0", "observation.noise_variance = 0"},
      {"fwhm=0", "observation.psf.fwhm = 0 (--set fwhm=0): must be > 0"},
      {"beta=1", "observation.psf.beta = 1 (--set beta=1): must be > 1 when psf.model = moffat"},
      {"model=image", "observation.psf.file = \"\" (default): must be a file name, required when psf.model = image; "
                      "observation.psf.model = image (--set model=image)"},
  };
  for (const auto& c : cases) EXPECT_THAT(invalid_set(c.set), HasSubstr(c.expected)) << c.set;
}

TEST(Errors, RangeErrorsFromYamlNameTheLine) {
  EXPECT_THAT(invalid_yaml("fpfs:\n  bound: 35\n  npix: 63\n"), HasSubstr("fpfs.npix = 63 (bad.yaml:3)"));
}

TEST(Errors, CrossKeyChecks) {
  // sigma_shapelets must fit the stamp: < npix * pixel_scale / 4 = 64 * 0.2 / 4 = 3.2 arcsec.
  EXPECT_EQ(build_from("", {"sigma_shapelets=3.5"}).fpfs.sigma_shapelets, 3.5);  // pixel scale unknown: fine
  EXPECT_THAT(invalid_yaml("observation:\n  pixel_scale: 0.2\n", {"sigma_shapelets=3.5"}),
              AllOf(HasSubstr("fpfs.sigma_shapelets = 3.5 (--set sigma_shapelets=3.5)"),
                    HasSubstr("npix * pixel_scale / 4 = 3.2 arcsec"),
                    HasSubstr("observation.pixel_scale = 0.2 (bad.yaml:2)")));
  EXPECT_EQ(build_from("", {"pixel_scale=0.2", "sigma_shapelets=3.1"}).fpfs.sigma_shapelets, 3.1);
  // beta > 1 matters only for the Moffat model; an image PSF with its file is fine.
  EXPECT_EQ(build_from("", {"model=gaussian", "beta=1"}).observation.psf.beta, 1.0);
  EXPECT_EQ(build_from("", {"model=image", "file=psf.fits"}).observation.psf.file, "psf.fits");
}

TEST(Errors, OnlyTheEffectiveValueIsChecked) {
  EXPECT_EQ(build_from("fpfs:\n  npix: 63\n", {"npix=32"}).fpfs.npix, 32);
}

TEST(Errors, RangeErrorOfAPresetKeyNamesThePreset) {
  EXPECT_THAT(invalid_yaml("preset: paper_table1\nobservation:\n  pixel_scale: 0.02\n"),
              AllOf(HasSubstr("fpfs.sigma_shapelets = 0.52 (from preset paper_table1)"),
                    HasSubstr("observation.pixel_scale = 0.02 (bad.yaml:3)")));
}

TEST(Errors, MalformedYamlGivesTheLine) {
  const std::string message = invalid_yaml("fpfs:\n  npix: 64\n  c0: [1, 2\n  bound: 3\n");
  EXPECT_THAT(message, HasSubstr("malformed YAML"));
  EXPECT_THAT(message, ::testing::ContainsRegex("bad\\.yaml:[34]:[0-9]+: malformed YAML"));
  EXPECT_THAT(invalid_yaml("fpfs:\n  npix: 64\n bound: 3\n"), ::testing::ContainsRegex("bad\\.yaml:3:"));
  EXPECT_THAT(invalid_yaml("a: 1\n---\nb: 2\n"), HasSubstr("expected one YAML document, found 2"));
}

// yaml-cpp 0.7's LoadAll looped forever, allocating, on a stray ',' (found by fuzz_settings on
// "!\n,--2<---..."; the daemon takes YAML text in EstimatorConfig.yaml): it must be an error.
TEST(Errors, StrayCommaIsMalformedYamlNotAHang) {
  for (const char* text : {",", " ,", "! ,", ",-", "#\n,", "fpfs:\n  npix: 64\n,"}) {
    SCOPED_TRACE(text);
    EXPECT_THAT(invalid_yaml(text), HasSubstr("malformed YAML"));
  }
}

TEST(Errors, DuplicateKeysInOneFile) {
  EXPECT_THAT(invalid_yaml("fpfs:\n  c0: 1\n  c0: 2\n"),
              HasSubstr("duplicate key \"fpfs.c0\" (bad.yaml:3), first given at bad.yaml:2"));
  EXPECT_THAT(invalid_yaml("fpfs:\n  c0: 1\nfpfs.c0: 2\n"), HasSubstr("duplicate key \"fpfs.c0\""));
}

TEST_F(TempDir, MissingFileIsNotFoundAndNamesThePath) {
  const std::string path = (dir_ / "missing.yaml").string();
  const std::string message =
      error_message([&] { ConfigBuilder().add_yaml_file(path); }, core::ErrorCode::kNotFound);
  EXPECT_THAT(message, HasSubstr(path));
  EXPECT_THAT(error_message([&] { ConfigBuilder().add_yaml_file(dir_.string()); }, core::ErrorCode::kInvalidArgument),
              HasSubstr("is a directory"));
}

TEST_F(TempDir, FileErrorsNameTheFile) {
  const std::string path = write("run.yaml", "fpfs:\n  c0: 8.4\n  c1: 1\n");
  const std::string message =
      error_message([&] { ConfigBuilder().add_yaml_file(path); }, core::ErrorCode::kInvalidArgument);
  EXPECT_THAT(message, HasSubstr(path + ":3"));
  EXPECT_THAT(message, HasSubstr("did you mean \"fpfs.c0\"?"));
}

TEST(Errors, AFailedAddLeavesTheBuilderUnchanged) {
  ConfigBuilder builder;
  builder.add_yaml_text("fpfs:\n  c0: 5\n", "good.yaml");
  EXPECT_THROW(builder.add_yaml_text("fpfs:\n  snr_min: 3\n  bogus: 1\n", "bad.yaml"), core::Error);
  EXPECT_THROW(builder.add_override("c0=abc"), core::Error);
  const Settings s = builder.build();
  EXPECT_EQ(s.fpfs.c0, 5.0);
  EXPECT_EQ(s.fpfs.snr_min, 12.0);
}

TEST(Validate, NamesTheFirstOffendingKey) {
  Settings s;
  s.fpfs.npix = 65;
  s.fpfs.c0 = -1;
  std::string message = error_message([&] { validate(s); }, core::ErrorCode::kInvalidArgument);
  EXPECT_THAT(message, HasSubstr("fpfs.npix = 65: must be an even integer in [16, 512]"));
  s = Settings{};
  s.fpfs.omega_v = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(error_message([&] { validate(s); }, core::ErrorCode::kInvalidArgument), HasSubstr("fpfs.omega_v = .nan"));
  s = Settings{};
  s.fpfs.preset = "mine";
  EXPECT_THAT(error_message([&] { validate(s); }, core::ErrorCode::kInvalidArgument),
              HasSubstr("preset = mine: must be one of anacal071, paper_table1"));
  s = Settings{};
  s.fpfs.sigma_shapelets1 = std::numeric_limits<double>::infinity();
  EXPECT_THAT(error_message([&] { validate(s); }, core::ErrorCode::kInvalidArgument),
              HasSubstr("fpfs.sigma_shapelets1 = .inf: must be a finite number"));
}

}  // namespace
}  // namespace anacal::config

namespace anacal::config {
namespace {

using ::testing::HasSubstr;

// Layering over given settings (a server's defaults) needs no dump and re-parse: the base values
// are kept to the last bit, a preset still resets the whole fpfs block (the base's too), and a
// problem in a base value is reported with the base's name.
TEST(FromSettings, KeepsTheBaseAndAPresetResetsItsFpfsBlock) {
  Settings base;
  base.fpfs.snr_min = 0.1 + 0.2;  // not the shortest text of any decimal
  base.fpfs.npix = 48;
  base.observation.mag_zero = 27.1;
  const Settings kept = ConfigBuilder::from_settings(base, "server defaults").build();
  EXPECT_EQ(kept.fpfs.snr_min, 0.1 + 0.2);
  EXPECT_EQ(kept.fpfs.npix, 48);
  EXPECT_EQ(settings_sha256(kept), settings_sha256(base));

  ConfigBuilder preset = ConfigBuilder::from_settings(base, "server defaults");
  preset.add_override("preset=paper_table1");
  const Settings p = preset.build();
  EXPECT_EQ(p.fpfs.preset, "paper_table1");
  EXPECT_EQ(p.fpfs.npix, fpfs_preset("paper_table1").npix);   // base's fpfs block gone
  EXPECT_EQ(p.fpfs.snr_min, fpfs_preset("paper_table1").snr_min);
  EXPECT_EQ(p.observation.mag_zero, 27.1);                     // the rest of base kept
}

// Typed values: exact (no decimal rounding), checked like a --set and named by their origin,
// NaN = none for an optional key, and in order with the other entries (the last one wins).
TEST(TypedValues, AreExactCheckedAndOrdered) {
  ConfigBuilder b;
  b.add_override("snr_min=5");
  b.set_number("snr_min", 0.1 + 0.2, "estimator.snr_min");
  b.set_integer("fpfs.npix", 48, "estimator.npix");
  b.set_number("m00_max", std::nan(""), "estimator.m00_max");
  b.set_string("observation.psf.file", "a \"quoted\"\nname.fits", "psf");
  const Settings s = b.build();
  EXPECT_EQ(s.fpfs.snr_min, 0.1 + 0.2);
  EXPECT_EQ(s.fpfs.npix, 48);
  EXPECT_FALSE(s.fpfs.m00_max.has_value());
  EXPECT_EQ(s.observation.psf.file, "a \"quoted\"\nname.fits");

  ConfigBuilder later;
  later.set_number("snr_min", 7, "typed");
  later.add_override("snr_min=9");
  EXPECT_EQ(later.build().fpfs.snr_min, 9);

  ConfigBuilder bad;
  const std::string wrong_type = testing::error_message([&] { bad.set_number("fpfs.npix", 48.5, "estimator.npix"); },
                                                        core::ErrorCode::kInvalidArgument);
  EXPECT_THAT(wrong_type, HasSubstr("fpfs.npix (estimator.npix)"));
  const std::string unknown = testing::error_message([&] { bad.set_integer("no_such_key", 1, "estimator.x"); },
                                                     core::ErrorCode::kInvalidArgument);
  EXPECT_THAT(unknown, HasSubstr("no_such_key"));
}

}  // namespace
}  // namespace anacal::config
