// The fit's text inputs: profile, covariance and bias tables, and their error messages.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <string>
#include <unistd.h>

#include "anacal/core/error.h"
#include "anacal/fit/fit_io.h"

namespace anacal::fit {
namespace {

class FitIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("anacal_fit_io_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::string error_of(const std::function<void()>& f) {
    try {
      f();
    } catch (const core::Error& e) {
      return e.what();
    }
    return "no error";
  }
  std::filesystem::path dir_;
};

TEST_F(FitIo, ReadsProfilesWithEitherErrorColumn) {
  const std::string p1 = write("p1.csv", "# z: 0.25\ntheta_lo,theta_hi,theta_mean,g_t,g_t_err\n15,47,30,0.1,0.01\n47,79,60,0.05,0.005\n");
  const ProfileData d = read_profile_csv(p1);
  ASSERT_EQ(d.g_t.size(), 2u);
  EXPECT_EQ(d.theta_hi[1], 79);
  EXPECT_EQ(d.sigma[0], 0.01);
  EXPECT_EQ(d.source, p1);
  const ProfileData d2 = read_profile_csv(write("p2.csv", "theta_lo, theta_hi, g_t, sigma\n15, 47, 0.1, 0.02\n"));
  EXPECT_EQ(d2.sigma[0], 0.02);
  const ProfileData d3 = read_profile_csv(write("p3.csv", "theta_lo,theta_hi,g_t\n15,47,0.1\n"));
  EXPECT_TRUE(d3.sigma.empty());
}

TEST_F(FitIo, ProfileErrorsNameTheFileAndLine) {
  const std::string missing = write("m.csv", "theta_lo,theta_hi,g_x\n15,47,0.1\n");
  EXPECT_NE(error_of([&] { read_profile_csv(missing); }).find("missing column 'g_t'"), std::string::npos);
  const std::string ragged = write("r.csv", "theta_lo,theta_hi,g_t\n15,47\n");
  EXPECT_NE(error_of([&] { read_profile_csv(ragged); }).find("r.csv:2"), std::string::npos);
  const std::string word = write("w.csv", "theta_lo,theta_hi,g_t\n15,47,abc\n");
  EXPECT_NE(error_of([&] { read_profile_csv(word); }).find("not a number"), std::string::npos);
  try {
    read_profile_csv((dir_ / "absent.csv").string());
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kNotFound);
  }
}

TEST_F(FitIo, CovarianceChecks) {
  const std::string good = write("c.csv", "# covariance\n4e-4, 1e-5\n1e-5, 1e-4\n");
  const std::vector<double> c = read_covariance_csv(good, 2);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[1], 1e-5);
  EXPECT_NE(error_of([&] { read_covariance_csv(good, 3); }).find("has 2 rows, the profile has 3 bins"), std::string::npos);
  const std::string ragged = write("c2.csv", "1,0\n0\n");
  EXPECT_NE(error_of([&] { read_covariance_csv(ragged); }).find("must be square"), std::string::npos);
  const std::string asym = write("c3.csv", "1,0.5\n0.4,1\n");
  EXPECT_NE(error_of([&] { read_covariance_csv(asym); }).find("c3.csv: the covariance is not symmetric"), std::string::npos);
  const std::string not_pd = write("c4.csv", "1,2\n2,1\n");
  EXPECT_NE(error_of([&] { read_covariance_csv(not_pd); }).find("c4.csv: the covariance is not positive-definite"),
            std::string::npos);
  const std::string with_nan = write("c5.csv", "1,nan\nnan,1\n");
  EXPECT_NE(error_of([&] { read_covariance_csv(with_nan); }).find("not finite"), std::string::npos)
      << error_of([&] { read_covariance_csv(with_nan); });
}

TEST_F(FitIo, BiasTable) {
  const BiasTable t = read_bias_csv(write("b.csv", "g_true,m,sigma_m\n0.02,0.001,0.002\n0.05,0.003,0.002\n"));
  ASSERT_EQ(t.g_true.size(), 2u);
  EXPECT_EQ(t.m[1], 0.003);
  const std::string bad = write("b2.csv", "g_true,m\n0.02,0.001\n");
  EXPECT_NE(error_of([&] { read_bias_csv(bad); }).find("missing column 'sigma_m'"), std::string::npos);
}

}  // namespace
}  // namespace anacal::fit
