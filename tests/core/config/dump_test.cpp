// The canonical dump, its round trip and the settings SHA-256.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <sstream>

#include "anacal/config/config_builder.h"
#include "anacal/core/sha256.h"
#include "config_test_util.h"

namespace anacal::config {
namespace {

using ::testing::HasSubstr;
using testing::build_from;

// Field-by-field equality, independent of the dump.
void expect_same(const Settings& a, const Settings& b) {
  EXPECT_EQ(a.fpfs.preset, b.fpfs.preset);
  EXPECT_EQ(a.fpfs.npix, b.fpfs.npix);
  EXPECT_EQ(a.fpfs.kmax_thres, b.fpfs.kmax_thres);
  EXPECT_EQ(a.fpfs.bound, b.fpfs.bound);
  EXPECT_EQ(a.fpfs.sigma_shapelets, b.fpfs.sigma_shapelets);
  EXPECT_EQ(a.fpfs.sigma_shapelets1, b.fpfs.sigma_shapelets1);
  EXPECT_EQ(a.fpfs.sigma_shapelets2, b.fpfs.sigma_shapelets2);
  EXPECT_EQ(a.fpfs.pthres, b.fpfs.pthres);
  EXPECT_EQ(a.fpfs.fthres, b.fpfs.fthres);
  EXPECT_EQ(a.fpfs.omega_r2, b.fpfs.omega_r2);
  EXPECT_EQ(a.fpfs.r2_min, b.fpfs.r2_min);
  EXPECT_EQ(a.fpfs.omega_v, b.fpfs.omega_v);
  EXPECT_EQ(a.fpfs.v_min, b.fpfs.v_min);
  EXPECT_EQ(a.fpfs.snr_min, b.fpfs.snr_min);
  EXPECT_EQ(a.fpfs.c0, b.fpfs.c0);
  EXPECT_EQ(a.fpfs.m00_max, b.fpfs.m00_max);
  EXPECT_EQ(a.fpfs.threshold_units, b.fpfs.threshold_units);
  EXPECT_EQ(a.observation.pixel_scale, b.observation.pixel_scale);
  EXPECT_EQ(a.observation.mag_zero, b.observation.mag_zero);
  EXPECT_EQ(a.observation.noise_variance, b.observation.noise_variance);
  EXPECT_EQ(a.observation.psf.model, b.observation.psf.model);
  EXPECT_EQ(a.observation.psf.fwhm, b.observation.psf.fwhm);
  EXPECT_EQ(a.observation.psf.beta, b.observation.psf.beta);
  EXPECT_EQ(a.observation.psf.file, b.observation.psf.file);
  EXPECT_EQ(a.observation.psf.hdu, b.observation.psf.hdu);
}

void expect_round_trip(const Settings& s) {
  for (bool comments : {true, false}) {
    const std::string text = dump_yaml(s, comments);
    const Settings back = build_from(text, {}, "dump.yaml");
    expect_same(s, back);
    EXPECT_EQ(dump_yaml(back, comments), text);
    EXPECT_EQ(settings_sha256(back), settings_sha256(s));
  }
}

TEST(Dump, DefaultsAreCanonicalYaml) {
  const std::string expected =
      "preset: anacal071\n"
      "fpfs:\n"
      "  npix: 64\n"
      "  kmax_thres: 1e-12\n"
      "  bound: 35\n"
      "  sigma_shapelets: 0.52\n"
      "  sigma_shapelets1: -1\n"
      "  sigma_shapelets2: -1\n"
      "  pthres: 0.12\n"
      "  fthres: 8\n"
      "  omega_r2: 4.8\n"
      "  r2_min: 0.1\n"
      "  omega_v: 0.9\n"
      "  v_min: 0.45\n"
      "  snr_min: 12\n"
      "  c0: 8.4\n"
      "  m00_max: 500\n"
      "  threshold_units: absolute\n"
      "observation:\n"
      "  pixel_scale: null\n"
      "  mag_zero: 30\n"
      "  noise_variance: null\n"
      "  psf:\n"
      "    model: moffat\n"
      "    fwhm: 0.8\n"
      "    beta: 2.5\n"
      "    file: \"\"\n"
      "    hdu: \"\"\n";
  EXPECT_EQ(dump_yaml(Settings{}, false), expected);
}

TEST(Dump, KnownKeysAreInDumpOrder) {
  const auto keys = known_keys();
  ASSERT_EQ(keys.size(), 25u);
  EXPECT_EQ(keys.front(), "preset");
  EXPECT_EQ(keys[1], "fpfs.npix");
  EXPECT_EQ(keys[16], "fpfs.threshold_units");
  EXPECT_EQ(keys.back(), "observation.psf.hdu");
  // Each key's leaf appears in the dump in the same order.
  const std::string dump = dump_yaml(Settings{}, false);
  std::size_t pos = 0;
  for (const auto& key : keys) {
    const std::string leaf = key.substr(key.rfind('.') + 1) + ": ";
    auto found = dump.find(leaf, pos);
    ASSERT_NE(found, std::string::npos) << key;
    pos = found;
  }
}

TEST(Dump, EveryKeyHasACommentAndTheHeaderExplainsPrecedenceAndUnits) {
  const std::string dump = dump_yaml(Settings{}, true);
  EXPECT_THAT(dump, HasSubstr("defaults < YAML files (in the order given) < --set key=value"));
  EXPECT_THAT(dump, HasSubstr("zero_point_ratio = 10^((mag_zero - 30)/2.5)"));
  EXPECT_THAT(dump, HasSubstr("dimensionless r2_min"));
  EXPECT_THAT(dump, HasSubstr("SHA-256 identifies the effective values only"));
  EXPECT_THAT(dump, HasSubstr("# sha256: " + settings_sha256(Settings{})));
  EXPECT_THAT(dump, HasSubstr("# Allowed: an even integer in [16, 512]."));
  EXPECT_THAT(dump, HasSubstr("# Allowed: in [0.06, 1)."));

  std::istringstream lines(dump);
  std::string line, previous;
  int values = 0;
  while (std::getline(lines, line)) {
    auto start = line.find_first_not_of(' ');
    if (start != std::string::npos && line[start] != '#' && line.back() != ':') {
      ++values;
      EXPECT_EQ(previous.substr(previous.find_first_not_of(' '), 10), "# Allowed:") << line;
    }
    previous = line;
  }
  EXPECT_EQ(values, 25);
}

TEST(Dump, RoundTripsBothPresets) {
  for (const auto& name : preset_names()) {
    Settings s;
    s.fpfs = fpfs_preset(name);
    expect_round_trip(s);
  }
  EXPECT_THAT(dump_yaml(build_from("preset: paper_table1\n"), false),
              HasSubstr("preset: paper_table1\nfpfs:\n  npix: 64\n"));
  EXPECT_THAT(dump_yaml(build_from("preset: paper_table1\n"), false), HasSubstr("  threshold_units: sigma\n"));
}

TEST(Dump, RoundTripsUnusualValuesExactly) {
  Settings s;
  s.fpfs = fpfs_preset("paper_table1");
  s.fpfs.c0 = 0.1 + 0.2;  // 0.30000000000000004: needs 17 digits
  s.fpfs.kmax_thres = 1e-300;
  s.fpfs.omega_r2 = 1.0 / 3.0;
  s.fpfs.v_min = 0.0;
  s.fpfs.sigma_shapelets1 = -0.0;
  s.fpfs.sigma_shapelets2 = 0.45;
  s.fpfs.m00_max.reset();
  s.observation.pixel_scale = 0.168;
  s.observation.noise_variance = 0.3549;
  s.observation.mag_zero = 27.0;
  s.observation.psf.model = "image";
  s.observation.psf.file = "dir with space/psf: \"i\" \\ #1.fits";
  s.observation.psf.hdu = "1";
  ASSERT_NO_THROW(validate(s));
  expect_round_trip(s);
  EXPECT_THAT(dump_yaml(s, false), HasSubstr("  c0: 0.30000000000000004\n"));
  EXPECT_THAT(dump_yaml(s, false), HasSubstr("  m00_max: null\n"));
}

TEST(Dump, EveryDumpedValueIsAcceptedBySet) {
  Settings s;
  s.observation.pixel_scale = 0.2;
  s.fpfs.snr_min = 10.5;
  const std::string dump = dump_yaml(s, false);
  ConfigBuilder builder;
  std::istringstream lines(dump);
  std::string line;
  std::size_t key = 0;
  const auto keys = known_keys();
  while (std::getline(lines, line)) {
    if (line.back() == ':') continue;  // a section
    const std::string value = line.substr(line.find(": ") + 2);
    builder.add_override(keys.at(key++) + "=" + value);
  }
  EXPECT_EQ(key, keys.size());
  expect_same(builder.build(), s);
}

TEST(Sha256, StableForEqualSettingsAndCoversValuesOnly) {
  const Settings a = build_from("fpfs:\n  c0: 8.4\n");
  const Settings b;
  EXPECT_EQ(settings_sha256(a), settings_sha256(b));
  EXPECT_EQ(settings_sha256(b), core::sha256_hex(dump_yaml(b, false)));
  EXPECT_EQ(settings_sha256(b).size(), 64u);
  EXPECT_NE(core::sha256_hex(dump_yaml(b, true)), settings_sha256(b));  // comments are not hashed
}

TEST(Sha256, ChangesWhenAnyValueChanges) {
  const std::vector<std::pair<std::string, std::function<void(Settings&)>>> changes = {
      {"preset", [](Settings& s) { s.fpfs.preset = "paper_table1"; }},
      {"npix", [](Settings& s) { s.fpfs.npix = 32; }},
      {"kmax_thres", [](Settings& s) { s.fpfs.kmax_thres = 1e-11; }},
      {"bound", [](Settings& s) { s.fpfs.bound = 36; }},
      {"sigma_shapelets", [](Settings& s) { s.fpfs.sigma_shapelets = 0.53; }},
      {"sigma_shapelets1", [](Settings& s) { s.fpfs.sigma_shapelets1 = 0.3; }},
      {"sigma_shapelets2", [](Settings& s) { s.fpfs.sigma_shapelets2 = 0.3; }},
      {"pthres", [](Settings& s) { s.fpfs.pthres = 0.13; }},
      {"fthres", [](Settings& s) { s.fpfs.fthres = 7.0; }},
      {"omega_r2", [](Settings& s) { s.fpfs.omega_r2 = 4.9; }},
      {"r2_min", [](Settings& s) { s.fpfs.r2_min = 0.2; }},
      {"omega_v", [](Settings& s) { s.fpfs.omega_v = 1.0; }},
      {"v_min", [](Settings& s) { s.fpfs.v_min = 0.5; }},
      {"snr_min", [](Settings& s) { s.fpfs.snr_min = 12.000000000000002; }},
      {"c0", [](Settings& s) { s.fpfs.c0 = 8.5; }},
      {"m00_max", [](Settings& s) { s.fpfs.m00_max.reset(); }},
      {"threshold_units", [](Settings& s) { s.fpfs.threshold_units = ThresholdUnits::kSigma; }},
      {"pixel_scale", [](Settings& s) { s.observation.pixel_scale = 0.2; }},
      {"mag_zero", [](Settings& s) { s.observation.mag_zero = 27.0; }},
      {"noise_variance", [](Settings& s) { s.observation.noise_variance = 0.1; }},
      {"model", [](Settings& s) { s.observation.psf.model = "gaussian"; }},
      {"fwhm", [](Settings& s) { s.observation.psf.fwhm = 0.7; }},
      {"beta", [](Settings& s) { s.observation.psf.beta = 3.0; }},
      {"file", [](Settings& s) { s.observation.psf.file = "psf.fits"; }},
      {"hdu", [](Settings& s) { s.observation.psf.hdu = "PSF"; }},
  };
  EXPECT_EQ(changes.size(), known_keys().size());
  const std::string base = settings_sha256(Settings{});
  std::vector<std::string> seen = {base};
  for (const auto& [name, change] : changes) {
    Settings s;
    change(s);
    const std::string sha = settings_sha256(s);
    EXPECT_THAT(seen, ::testing::Not(::testing::Contains(sha))) << name;
    seen.push_back(sha);
  }
}

}  // namespace
}  // namespace anacal::config
