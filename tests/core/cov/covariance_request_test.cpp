// The request layer of core/cov (what `anacal-cli covariance`, `fit catalog --richness-bin` and the
// server share): option values to CovarianceConfig, and the CSV/JSON texts of a result.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/cov/covariance_file.h"
#include "anacal/cov/covariance_request.h"

namespace anacal::cov {
namespace {

CovarianceRequest quick() {
  CovarianceRequest q;
  q.bins = "edges:15,47,79";
  q.n_clusters = 360.0, q.mean_bias = 9.0;
  return q;
}

TEST(CovarianceRequest, TranslatesTheOptions) {
  CovarianceRequest q = quick();
  q.richness_lo = 60, q.richness_hi = 90;
  q.z_lens_min = 0.25, q.z_lens_max = 0.35;
  q.z_source = 1.2;
  q.variant = "codelike";
  q.counts_z_min = 0.3, q.counts_z_max = 0.5, q.counts_z_shells = 3;
  q.area_deg2 = 1000, q.n_source = 20, q.sigma_gamma = 0.25, q.threads = 2;
  const CovarianceConfig c = covariance_config(q);
  EXPECT_EQ(c.lambda_lo, 60);
  EXPECT_EQ(c.lambda_hi, 90);
  EXPECT_EQ(c.edges_arcsec, (std::vector<double>{15, 47, 79}));
  EXPECT_EQ(c.z_halo_min, 0.25);
  EXPECT_EQ(c.z_halo_max, 0.35);
  EXPECT_EQ(c.z_source, 1.2);
  EXPECT_EQ(c.variant, Variant::kCodelike);
  EXPECT_EQ(*c.n_clusters, 360.0);
  EXPECT_EQ(*c.mean_bias, 9.0);
  EXPECT_EQ(c.counts.z_min, 0.3);
  EXPECT_EQ(c.counts.z_max, 0.5);
  EXPECT_EQ(c.counts.z_shells, 3);
  EXPECT_EQ(c.area_deg2, 1000);
  EXPECT_EQ(c.n_source_arcmin2, 20);
  EXPECT_EQ(c.sigma_gamma, 0.25);
  EXPECT_EQ(c.threads, 2);
}

TEST(CovarianceRequest, BadOptionsNameThemselves) {
  auto message = [](const CovarianceRequest& q) {
    try {
      covariance_config(q);
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CovarianceRequest q = quick();
  q.mean_bias.reset();
  EXPECT_NE(message(q).find("--n-clusters and --mean-bias go together"), std::string::npos);
  q = quick();
  q.variant = "other";
  EXPECT_NE(message(q), "no error");
  q = quick();
  q.bins = "linear:15";
  EXPECT_NE(message(q).find("linear:15"), std::string::npos) << message(q);
}

TEST(CovarianceRequest, TextsAreTheFileAndTheJson) {
  const CovarianceResult r = run_covariance(quick());
  const std::string path =
      (std::filesystem::temp_directory_path() / ("anacal_test_covreq_" + std::to_string(::getpid()) + ".csv")).string();
  std::filesystem::remove(path);
  write_covariance_csv(path, r);
  std::stringstream file;
  file << std::ifstream(path).rdbuf();
  EXPECT_EQ(covariance_csv(r), file.str());
  const analysis::Covariance back = analysis::read_covariance_csv(path, 2);
  EXPECT_EQ(back.values, r.total);
  std::filesystem::remove(path);

  const std::string text = covariance_json(r);
  ASSERT_EQ(text.back(), '\n');
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["n_clusters"].get<double>(), 360.0);
  EXPECT_EQ(j["covariance"][0][1].get<double>(), r(0, 1));
  EXPECT_EQ(j["sigma"].size(), 2u);
  EXPECT_EQ(j["sigma_diag"]["shot_x_shape"].size(), 2u);
  EXPECT_EQ(j["inputs"]["richness_bin"], "120,200");
}

}  // namespace
}  // namespace anacal::cov
