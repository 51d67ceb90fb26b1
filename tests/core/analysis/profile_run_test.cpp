// The request layer of the profile (what `anacal-cli profile`, `fit catalog` and the server share):
// prepare/compute equal the direct sums, settings and outputs are refused with messages naming
// the option, the files are written, and galaxy_model(run) is the model file read back bit for bit.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>
#include <unistd.h>
#include <vector>

#include "anacal/analysis/model.h"
#include "anacal/analysis/profile_io.h"
#include "anacal/analysis/profile_run.h"
#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/io/table.h"
#include "temp_dir.h"

namespace anacal::analysis {
namespace {

using anacal::testing::TempDir;  // tests/support/temp_dir.h

// A catalogue of n sources scattered over a 600 × 600 px image with tangential-ish shapes.
std::string write_catalogue(const TempDir& dir, const std::string& name, int n, std::uint64_t seed) {
  core::Rng rng(seed);
  std::vector<double> x, y, e1, e2, de1, de2, w, dw1, dw2;
  for (int i = 0; i < n; ++i) {
    x.push_back(600 * rng.uniform());
    y.push_back(600 * rng.uniform());
    e1.push_back(0.3 * (rng.uniform() - 0.5));
    e2.push_back(0.3 * (rng.uniform() - 0.5));
    de1.push_back(0.6 + 0.2 * rng.uniform());
    de2.push_back(0.6 + 0.2 * rng.uniform());
    w.push_back(0.5 + 0.5 * rng.uniform());
    dw1.push_back(0.1 * (rng.uniform() - 0.5));
    dw2.push_back(0.1 * (rng.uniform() - 0.5));
  }
  io::Table t;
  t.add("x", x), t.add("y", y);
  t.add("fpfs_e1", e1), t.add("fpfs_e2", e2), t.add("fpfs_de1_dg1", de1), t.add("fpfs_de2_dg2", de2);
  t.add("fpfs_w", w), t.add("fpfs_dw_dg1", dw1), t.add("fpfs_dw_dg2", dw2);
  t.header().set("PIXSCALE", 0.2);
  const std::string path = dir.file(name);
  io::write_fits_table(path, t);
  return path;
}

std::string error_of(const std::function<void()>& f, core::ErrorCode want = core::ErrorCode::kInvalidArgument) {
  try {
    f();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), want) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

ProfileRequest request(const std::vector<std::string>& cats) {
  ProfileRequest q;
  q.catalogues = cats;
  q.center = LensCenter{299.5, 299.5};
  q.bins = "linear:10:60:4";
  return q;
}

TEST(ProfileRun, EqualsTheDirectSums) {
  TempDir dir;
  const std::vector<std::string> cats = {write_catalogue(dir, "a.fits", 400, 1), write_catalogue(dir, "b.fits", 400, 2)};
  ProfileRequest q = request(cats);
  q.sectors = 3;
  const ProfileRun run = run_profile(q);
  EXPECT_EQ(run.errors.method, ErrorMethod::kJackknife);  // auto: 6 units
  ASSERT_EQ(run.parts.size(), 6u);
  EXPECT_EQ(run.names[4], "b.fits#sector1");
  const RadialBins bins({10, 22.5, 35, 47.5, 60});
  EXPECT_EQ(run.bins, bins);
  std::vector<ProfileSums> direct;
  for (const auto& c : cats) {
    auto s = catalogue_sector_sums(SourceColumns::from_table(io::read_fits_table(c), c), *q.center, bins, 3);
    for (auto& u : s) direct.push_back(u);
  }
  ASSERT_EQ(direct.size(), run.parts.size());
  for (std::size_t k = 0; k < direct.size(); ++k) EXPECT_TRUE(direct[k] == run.parts[k]) << k;
  const Profile p = estimate_profile(direct, ErrorOptions::parse("jackknife"));
  for (std::size_t b = 0; b < 4; ++b) {
    EXPECT_EQ(run.profile.bins[b].g_t, p.bins[b].g_t);
    EXPECT_EQ(run.profile.bins[b].g_t_err, p.bins[b].g_t_err);
  }
  EXPECT_EQ(run.profile.cov_t, p.cov_t);
  EXPECT_EQ(run.rows, 800);
}

TEST(ProfileRun, SettingsAreCheckedBeforeReading) {
  ProfileRequest q = request({"/nonexistent/a.fits"});
  q.center.reset();
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--center X,Y is required"), std::string::npos);
  q = request({});
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("needs catalogues or --sums"), std::string::npos);
  q = request({"/nonexistent/a.fits"});
  q.bins_unit = "mpc";
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--bins-unit mpc needs --z-lens"), std::string::npos);
  q = request({"/nonexistent/a.fits", "/nonexistent/b.fits", "/nonexistent/c.fits"});
  q.group_size = 2;
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--group-size 2 does not divide the 3"), std::string::npos);
  q = request({"/nonexistent/a.fits"});
  q.pixel_scale = -1;
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--pixel-scale"), std::string::npos);
  // Valid settings: nothing is read yet, so the missing file only matters in compute_profile.
  ProfileRun run = prepare_profile(request({"/nonexistent/a.fits"}));
  EXPECT_EQ(run.errors.method, ErrorMethod::kShapeNoise);  // auto with one unit
  ProfileOutputs out;
  out.profile = "/nonexistent/p.csv";
  out.covariance = "/nonexistent/c.csv";
  EXPECT_NE(error_of([&] { check_profile_outputs(run, out); }).find("--covariance-out needs --errors jackknife"),
            std::string::npos);
  EXPECT_ANY_THROW(compute_profile(run));
  EXPECT_NE(error_of([] { parse_lens_center("1,x"); }).find("--center '1,x'"), std::string::npos);
  EXPECT_EQ(parse_lens_center("12.5,-3").y, -3.0);
}

TEST(ProfileRun, WritesTheFilesAndTheModelReadsBackExactly) {
  TempDir dir;
  const std::vector<std::string> cats = {write_catalogue(dir, "a.fits", 500, 3), write_catalogue(dir, "b.fits", 500, 4)};
  const ProfileRun run = run_profile(request(cats));
  ProfileOutputs out;
  out.profile = dir.file("p.csv");
  out.model = dir.file("p.csv.model");
  out.covariance = dir.file("cov.csv");
  out.sums = dir.file("p.sums");
  check_profile_outputs(run, out);
  write_profile_outputs(run, out);
  for (const auto& f : {out.profile, out.model, out.covariance, out.sums}) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  EXPECT_NE(error_of([&] { check_profile_outputs(run, out); }, core::ErrorCode::kAlreadyExists).find("p.csv exists"),
            std::string::npos);
  const CsvTable t = read_csv_table(out.profile);
  EXPECT_EQ(t.meta.at("model"), "p.csv.model");
  EXPECT_EQ(t.meta.at("covariance"), "cov.csv");
  EXPECT_EQ(t.meta.at("catalogues"), "a.fits, b.fits");
  const std::vector<double> g = t.column("g_t");
  for (std::size_t b = 0; b < g.size(); ++b) EXPECT_EQ(g[b], run.profile.bins[b].g_t);
  EXPECT_EQ(read_covariance_csv(out.covariance, 4).values, run.profile.cov_t);

  const ProfileModel file = read_model_csv(out.model), mine = galaxy_model(run);
  ASSERT_EQ(file.num_bins(), mine.num_bins());
  const lensing::NfwLens lens(20.0, 0.3);
  std::vector<double> a(4), b(4);
  file.predict(lens, a);
  mine.predict(lens, b);
  EXPECT_EQ(a, b);
  // A pure merge of the sums file takes its bins from it and gives the same profile.
  ProfileRequest merge;
  merge.sums_files = {out.sums};
  merge.bins_given = false;
  const ProfileRun again = run_profile(merge);
  EXPECT_EQ(again.profile.cov_t, run.profile.cov_t);
}

}  // namespace
}  // namespace anacal::analysis
