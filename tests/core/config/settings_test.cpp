// Defaults (AnaCal 0.7.1 FpfsConfig), the paper preset and the zero-point ratio.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "anacal/config/config_builder.h"
#include "anacal/config/settings.h"
#include "config_test_util.h"

namespace anacal::config {
namespace {

using ::testing::HasSubstr;
using testing::error_message;

nlohmann::json reference_fpfs_config() {
  const std::string path = std::string(ANACAL_REFERENCE_DIR) + "/fpfs/isolated_exp/meta.json";
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return nlohmann::json::parse(in).at("anacal").at("fpfs_config");
}

TEST(Defaults, EqualAnaCal071FpfsConfigOfTheReferenceData) {
  const nlohmann::json ref = reference_fpfs_config();
  const FpfsSettings f;
  EXPECT_EQ(f.npix, ref.at("npix").get<int>());
  EXPECT_EQ(f.kmax_thres, ref.at("kmax_thres").get<double>());
  EXPECT_EQ(f.bound, ref.at("bound").get<int>());
  EXPECT_EQ(f.sigma_shapelets, ref.at("sigma_shapelets").get<double>());
  EXPECT_EQ(f.sigma_shapelets1, ref.at("sigma_shapelets1").get<double>());
  EXPECT_EQ(f.sigma_shapelets2, ref.at("sigma_shapelets2").get<double>());
  EXPECT_EQ(f.pthres, ref.at("pthres").get<double>());
  EXPECT_EQ(f.fthres, ref.at("fthres").get<double>());
  EXPECT_EQ(f.omega_r2, ref.at("omega_r2").get<double>());
  EXPECT_EQ(f.r2_min, ref.at("r2_min").get<double>());
  EXPECT_EQ(f.omega_v, ref.at("omega_v").get<double>());
  EXPECT_EQ(f.v_min, ref.at("v_min").get<double>());
  EXPECT_EQ(f.snr_min, ref.at("snr_min").get<double>());
  EXPECT_EQ(f.c0, ref.at("c0").get<double>());
  EXPECT_EQ(ref.size(), 14u) << "the reference FpfsConfig has keys this test does not compare";

  // Every FpfsConfig name is one of our keys.
  const auto keys = known_keys();
  for (const auto& [name, value] : ref.items())
    EXPECT_THAT(keys, ::testing::Contains("fpfs." + name)) << name;
}

TEST(Defaults, ListEveryValue) {
  const Settings s;
  EXPECT_EQ(s.fpfs.preset, "anacal071");
  EXPECT_EQ(s.fpfs.npix, 64);
  EXPECT_EQ(s.fpfs.kmax_thres, 1e-12);
  EXPECT_EQ(s.fpfs.bound, 35);
  EXPECT_EQ(s.fpfs.sigma_shapelets, 0.52);
  EXPECT_EQ(s.fpfs.sigma_shapelets1, -1.0);
  EXPECT_EQ(s.fpfs.sigma_shapelets2, -1.0);
  EXPECT_EQ(s.fpfs.pthres, 0.12);
  EXPECT_EQ(s.fpfs.fthres, 8.0);
  EXPECT_EQ(s.fpfs.omega_r2, 4.8);
  EXPECT_EQ(s.fpfs.r2_min, 0.1);
  EXPECT_EQ(s.fpfs.omega_v, 0.9);
  EXPECT_EQ(s.fpfs.v_min, 0.45);
  EXPECT_EQ(s.fpfs.snr_min, 12.0);
  EXPECT_EQ(s.fpfs.c0, 8.4);
  ASSERT_TRUE(s.fpfs.m00_max.has_value());
  EXPECT_EQ(*s.fpfs.m00_max, 500.0);
  EXPECT_EQ(s.fpfs.threshold_units, ThresholdUnits::kAbsolute);
  EXPECT_FALSE(s.observation.pixel_scale.has_value());
  EXPECT_EQ(s.observation.mag_zero, 30.0);
  EXPECT_FALSE(s.observation.noise_variance.has_value());
  EXPECT_EQ(s.observation.psf.model, "moffat");
  EXPECT_EQ(s.observation.psf.fwhm, 0.8);
  EXPECT_EQ(s.observation.psf.beta, 2.5);
  EXPECT_EQ(s.observation.psf.file, "");
  EXPECT_EQ(s.observation.psf.hdu, "");
  EXPECT_NO_THROW(validate(s));
  // An empty builder gives the defaults.
  EXPECT_EQ(dump_yaml(ConfigBuilder().build(), false), dump_yaml(s, false));
}

TEST(Presets, Names) { EXPECT_THAT(preset_names(), ::testing::ElementsAre("anacal071", "paper_table1")); }

TEST(Presets, Anacal071IsTheDefault) {
  Settings s;
  s.fpfs = fpfs_preset("anacal071");
  EXPECT_EQ(dump_yaml(s, false), dump_yaml(Settings{}, false));
}

TEST(Presets, PaperTable1UsesSigmaScaledValues) {
  const FpfsSettings p = fpfs_preset("paper_table1");
  EXPECT_EQ(p.preset, "paper_table1");
  EXPECT_EQ(p.threshold_units, ThresholdUnits::kSigma);
  EXPECT_EQ(p.c0, 4.0);
  EXPECT_EQ(p.omega_r2, 1.6);
  EXPECT_EQ(p.v_min, 0.8);
  EXPECT_EQ(p.omega_v, 1.6);
  // Everything else as anacal071.
  EXPECT_EQ(p.npix, 64);
  EXPECT_EQ(p.sigma_shapelets, 0.52);
  EXPECT_EQ(p.sigma_shapelets1, -1.0);
  EXPECT_EQ(p.sigma_shapelets2, -1.0);
  EXPECT_EQ(p.kmax_thres, 1e-12);
  EXPECT_EQ(p.bound, 35);
  EXPECT_EQ(p.fthres, 8.0);
  EXPECT_EQ(p.pthres, 0.12);
  EXPECT_EQ(p.snr_min, 12.0);
  EXPECT_EQ(p.r2_min, 0.1);
  ASSERT_TRUE(p.m00_max.has_value());
  EXPECT_EQ(*p.m00_max, 500.0);
  Settings s;
  s.fpfs = p;
  EXPECT_NO_THROW(validate(s));
}

TEST(Presets, UnknownNameListsTheKnownOnes) {
  const std::string message =
      error_message([] { fpfs_preset("paper"); }, core::ErrorCode::kInvalidArgument);
  EXPECT_THAT(message, HasSubstr("\"paper\""));
  EXPECT_THAT(message, HasSubstr("anacal071"));
  EXPECT_THAT(message, HasSubstr("paper_table1"));
}

TEST(ZeroPointRatio, IsTenToTheMagnitudeOffsetOverMinus2point5) {
  EXPECT_EQ(zero_point_ratio(30.0), 1.0);
  EXPECT_DOUBLE_EQ(zero_point_ratio(27.5), 0.1);
  EXPECT_DOUBLE_EQ(zero_point_ratio(32.5), 10.0);
  EXPECT_DOUBLE_EQ(zero_point_ratio(27.0), std::pow(10.0, -0.4 * 3.0));
}

}  // namespace
}  // namespace anacal::config
