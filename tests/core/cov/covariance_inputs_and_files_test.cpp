// Bad covariance inputs (clear errors naming the problem), variants, and the covariance CSV.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/cov/covariance_file.h"
#include "anacal/cov/gaussian_covariance.h"

namespace anacal::cov {
namespace {

// Throws core::Error with kInvalidArgument and a message containing `needle`.
template <class F>
void expect_invalid(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << needle << "'";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

CovarianceConfig quick() {
  CovarianceConfig c;
  c.n_clusters = 360.0, c.mean_bias = 9.0;
  c.edges_arcsec = {15, 47, 79};
  c.ell_max_factor = 10;
  return c;
}

TEST(CovarianceInputs, BadRichnessBins) {
  auto run = [](double lo, double hi) {
    CovarianceConfig c;
    c.lambda_lo = lo, c.lambda_hi = hi;
    return [c] { gaussian_covariance(c); };
  };
  expect_invalid(run(120, 120), "richness bin upper edge");  // empty
  expect_invalid(run(200, 120), "richness bin upper edge");
  expect_invalid(run(-5, 120), "richness bin lower edge");
  expect_invalid(run(0, 120), "richness bin lower edge");
  expect_invalid(run(NAN, 120), "richness bin lower edge");
  expect_invalid(run(120, INFINITY), "richness bin upper edge");
}

TEST(CovarianceInputs, RichnessBinWithoutClusters) {
  CovarianceConfig c;
  c.lambda_lo = 1e6, c.lambda_hi = 2e6;
  expect_invalid([&] { gaussian_covariance(c); }, "no clusters");
}

TEST(CovarianceInputs, BadAngularBins) {
  for (const auto& [edges, needle] : std::vector<std::pair<std::vector<double>, std::string>>{
           {{15}, "number of edges"},
           {{15, 15}, "increase"},
           {{47, 15}, "increase"},
           {{-1, 15}, "> 0 arcsec"},
           {{0, 15}, "> 0 arcsec"},
           {{15, NAN}, "> 0 arcsec"}}) {
    CovarianceConfig c = quick();
    c.edges_arcsec = edges;
    expect_invalid([&] { gaussian_covariance(c); }, needle);
  }
}

TEST(CovarianceInputs, OtherBadValues) {
  auto with = [](auto edit) {
    CovarianceConfig c = quick();
    edit(c);
    return [c] { gaussian_covariance(c); };
  };
  expect_invalid(with([](CovarianceConfig& c) { c.mean_bias.reset(); }), "both n_clusters and mean_bias");
  expect_invalid(with([](CovarianceConfig& c) { c.n_clusters = -1; }), "n_clusters");
  expect_invalid(with([](CovarianceConfig& c) { c.mean_bias = 0; }), "mean_bias");
  expect_invalid(with([](CovarianceConfig& c) { c.z_halo_max = 1.5; }), "halo slab z_max");
  expect_invalid(with([](CovarianceConfig& c) { c.z_halo_min = -0.1; }), "halo slab z_min");
  expect_invalid(with([](CovarianceConfig& c) { c.z_source = 0; }), "z_source");
  expect_invalid(with([](CovarianceConfig& c) { c.area_deg2 = 50000; }), "area_deg2");
  expect_invalid(with([](CovarianceConfig& c) { c.sigma_gamma = 0; }), "sigma_gamma");
  expect_invalid(with([](CovarianceConfig& c) { c.n_source_arcmin2 = -27; }), "source density");
  expect_invalid([] { parse_variant("clens"); }, "unknown variant 'clens'");
  EXPECT_EQ(parse_variant("paper"), Variant::kPaper);
  EXPECT_EQ(parse_variant("codelike"), Variant::kCodelike);
}

TEST(CovarianceInputs, ScalesWithTheInputs) {
  const CovarianceResult a = gaussian_covariance(quick());
  CovarianceConfig c = quick();
  c.n_clusters = 720.0;
  const CovarianceResult b = gaussian_covariance(c);
  // Shape noise and shot × C_κκ scale as 1/N; C_hh terms do not depend on N.
  EXPECT_NEAR(b.terms[kShotShape][0] / a.terms[kShotShape][0], 0.5, 1e-14);
  EXPECT_NEAR(b.terms[kShotKappa][1] / a.terms[kShotKappa][1], 0.5, 1e-14);
  EXPECT_NEAR(b.terms[kHaloKappa][3] / a.terms[kHaloKappa][3], 1.0, 1e-14);
  EXPECT_EQ(a.n, 2u);
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("anacal_test_cov_" + std::to_string(::getpid()) + "_" + name)).string();
}

TEST(CovarianceFile, RoundTripWithHeader) {
  const CovarianceResult r = gaussian_covariance(quick());
  const std::string path = temp_path("roundtrip.csv");
  std::filesystem::remove(path);
  write_covariance_csv(path, r);
  const analysis::Covariance m = analysis::read_covariance_csv(path);
  ASSERT_EQ(m.n, r.n);
  for (std::size_t k = 0; k < r.total.size(); ++k) EXPECT_EQ(m.values[k], r.total[k]);  // shortest round-trip form
  auto meta = [&](const std::string& key) {
    for (const auto& [k, v] : m.meta)
      if (k == key) return v;
    return std::string("<missing>");
  };
  EXPECT_EQ(meta("richness_bin"), "120,200");
  EXPECT_EQ(meta("n_clusters"), "360");
  EXPECT_EQ(meta("mean_bias"), "9");
  EXPECT_EQ(meta("counts_source"), "given");
  EXPECT_EQ(meta("theta_edges_arcsec"), "15,47,79");
  EXPECT_EQ(meta("variant"), "paper");
  EXPECT_EQ(meta("sigma_gamma"), "0.3");
  EXPECT_EQ(meta("n_s_arcmin2"), "27");
  EXPECT_NE(meta("f_sky"), "<missing>");
  // No overwrite unless asked; the old file stays intact.
  try {
    write_covariance_csv(path, r);
    ADD_FAILURE() << "overwrote";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kAlreadyExists);
  }
  write_covariance_csv(path, r, true);
  EXPECT_EQ(analysis::read_covariance_csv(path).n, r.n);
  std::filesystem::remove(path);
}

// The fit reads covariances through core/analysis: the header must not disturb it.
TEST(CovarianceFile, ReadableByTheProfileFit) {
  const CovarianceResult r = gaussian_covariance(quick());
  const std::string path = temp_path("for_fit.csv");
  std::filesystem::remove(path);
  write_covariance_csv(path, r);
  const analysis::Covariance c = analysis::read_covariance_csv(path, r.n);
  ASSERT_EQ(c.n, r.n);
  for (std::size_t k = 0; k < r.total.size(); ++k) EXPECT_EQ(c.values[k], r.total[k]);
  std::filesystem::remove(path);
}

TEST(CovarianceFile, BadFiles) {
  auto write = [](const std::string& name, const std::string& text) {
    const std::string p = temp_path(name);
    std::ofstream(p) << text;
    return p;
  };
  struct Case {
    std::string text, needle;
  };
  for (const Case& c : {Case{"1,2\n3\n", "1 values in a row of a 2-column"}, Case{"1,x\n3,4\n", "'x' is not a number"},
                        Case{"1,2\n3,4\n5,6\n", "not square"}, Case{"# only comments\n", "no covariance rows"},
                        Case{"1,inf\n3,4\n", "not finite"}}) {
    const std::string p = write("bad.csv", c.text);
    expect_invalid([&] { analysis::read_covariance_csv(p); }, c.needle);
    std::filesystem::remove(p);
  }
  try {
    analysis::read_covariance_csv(temp_path("missing.csv"));
    ADD_FAILURE();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kNotFound);
  }
  expect_invalid([] { analysis::write_covariance_csv(temp_path("x.csv"), {2, {1, 2, 3}, {}}, {}); }, "N*N");
}

}  // namespace
}  // namespace anacal::cov
