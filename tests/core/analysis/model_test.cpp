// The forward model: nodes and weights vs the per-galaxy sum Σ R g_T(θ_i)/Σ R, the area average
// vs direct integration, the spline table vs the exact NFW functions, scale cuts and model files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "anacal/analysis/model.h"
#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/lensing/nfw.h"

namespace anacal::analysis {
namespace {

// Sources uniform in area over 10–500″ with responses that rise toward the centre and scatter
// (some negative), as per-galaxy references.
struct Mock {
  std::vector<double> theta, r;
};

Mock make_mock(std::size_t n, std::uint64_t seed) {
  core::Rng rng(seed);
  Mock m;
  for (std::size_t i = 0; i < n; ++i) {
    const double th = std::sqrt(10.0 * 10.0 + rng.uniform() * (500.0 * 500.0 - 10.0 * 10.0));
    m.theta.push_back(th);
    m.r.push_back(0.5 * (1.0 + 0.15 * std::exp(-th / 60.0)) + 0.6 * rng.normal());
  }
  return m;
}

ProfileSums sums_of(const Mock& m, const RadialBins& bins, const ModelGridOptions& grid = {}) {
  ProfileSums s(bins, grid);
  for (std::size_t i = 0; i < m.theta.size(); ++i) {
    TangentialSource t;
    t.theta = m.theta[i];
    t.r_t = m.r[i];
    s.add(t);
  }
  return s;
}

std::vector<double> per_galaxy(const Mock& m, const RadialBins& bins, const std::function<double(double)>& g) {
  std::vector<long double> num(bins.size(), 0), den(bins.size(), 0);
  for (std::size_t i = 0; i < m.theta.size(); ++i) {
    const int b = bins.find(m.theta[i]);
    if (b < 0) continue;
    num[b] += static_cast<long double>(m.r[i]) * g(m.theta[i]);
    den[b] += m.r[i];
  }
  std::vector<double> out;
  for (std::size_t b = 0; b < bins.size(); ++b) out.push_back(static_cast<double>(num[b] / den[b]));
  return out;
}

const double kHaloes[][2] = {{1e14, 4.25}, {5e14, 3.88}, {1e15, 3.95}, {1.1e15, 3.95}, {3e15, 3.5}, {1e13, 8.0}};

TEST(ProfileModel, GalaxySumsMatchPerGalaxySumForNfw) {
  const Mock mock = make_mock(20000, 7);
  const RadialBins bins = RadialBins::paper_default();
  const ProfileModel model = ProfileModel::from_sums(sums_of(mock, bins));
  double worst = 0;
  for (const auto& h : kHaloes) {
    const lensing::NfwHalo halo(h[0], h[1], 0.25, 1.0);
    const auto& lens = halo.lens();
    const auto ref = per_galaxy(mock, bins, [&](double t) { return lens.radial(t).g_t; });
    std::vector<double> fast(bins.size()), exact(bins.size());
    model.predict(lens, fast);
    model.predict_exact(lens, exact);
    for (std::size_t b = 0; b < bins.size(); ++b) {
      EXPECT_NEAR(exact[b], ref[b], 1e-5 * std::abs(ref[b])) << "M " << h[0] << " bin " << b;
      EXPECT_NEAR(fast[b], ref[b], 1e-5 * std::abs(ref[b])) << "M " << h[0] << " bin " << b;
      worst = std::max(worst, std::abs(fast[b] / ref[b] - 1));
    }
  }
  std::printf("worst relative model error vs per-galaxy sum: %.3g\n", worst);
}

TEST(ProfileModel, SplineTableMatchesExactNfw) {
  double worst = 0;
  int compared = 0;
  for (double ts : {5.0, 30.0, 121.348597, 400.0, 2000.0})
    for (double ks : {0.01, 0.143715, 0.3}) {
      const lensing::NfwLens lens(ts, ks);
      const ProfileModel model = ProfileModel::area_average(RadialBins(BinSpec::parse("log:1:3000:40").edges));
      std::vector<double> fast(40), exact(40);
      model.predict(lens, fast);
      model.predict_exact(lens, exact);
      for (std::size_t b = 0; b < 40; ++b) {
        ASSERT_EQ(std::isnan(fast[b]), std::isnan(exact[b])) << ts << " " << ks << " bin " << b;
        if (std::isnan(exact[b])) continue;  // inside the κ = 1 curve
        ASSERT_NEAR(fast[b], exact[b], 1e-9 * std::abs(exact[b])) << ts << " " << ks << " bin " << b;
        worst = std::max(worst, std::abs(fast[b] / exact[b] - 1));
        ++compared;
      }
    }
  EXPECT_GT(compared, 400);
  std::printf("worst relative spline-table error: %.3g over %d bins\n", worst, compared);
}

TEST(ProfileModel, AreaAverageMatchesDirectIntegration) {
  const RadialBins bins = RadialBins::paper_default();
  const ProfileModel model = ProfileModel::area_average(bins);
  const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  std::vector<double> got(bins.size());
  model.predict(halo.lens(), got);
  // Direct 2-D integration of the tangential projection of the Cartesian shear field
  // (NfwLens::at) over each annulus, on a polar midpoint grid: 4000 radii x 8 azimuths.
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const int nr = 4000, nphi = 8;
    const double lo = bins.lo(b), hi = bins.hi(b), h = (hi - lo) / nr;
    long double num = 0, den = 0;
    for (int i = 0; i < nr; ++i) {
      const double r = lo + (i + 0.5) * h;
      for (int j = 0; j < nphi; ++j) {
        const double phi = 2 * std::numbers::pi * (j + 0.37) / nphi;
        const auto v = halo.lens().at(r * std::cos(phi), r * std::sin(phi));
        num += r * -(v.g1 * std::cos(2 * phi) + v.g2 * std::sin(2 * phi));
        den += r;
      }
    }
    const double ref = static_cast<double>(num / den);
    EXPECT_NEAR(got[b], ref, 1e-8 * ref) << "bin " << b;
  }
  // The same from explicit (here non-contiguous) edges.
  const ProfileModel gaps = ProfileModel::area_average(std::vector<double>{15, 111}, std::vector<double>{47, 143});
  const auto g2 = gaps.predict(halo.lens());
  EXPECT_DOUBLE_EQ(g2[0], got[0]);
  EXPECT_DOUBLE_EQ(g2[1], got[3]);
  EXPECT_THROW(ProfileModel::area_average(std::vector<double>{15, 111}, std::vector<double>{47}), core::Error);
  EXPECT_THROW(ProfileModel::area_average(std::vector<double>{15}, std::vector<double>{15}), core::Error);
  // Also different from the mid-bin value (the reason for averaging), most in the first bin.
  EXPECT_GT(std::abs(got[0] / halo.lens().radial(31.0).g_t - 1), 5e-3);
}

TEST(ProfileModel, PolynomialsAreExactAndGenericProfilesWork) {
  const Mock mock = make_mock(3000, 3);
  const RadialBins bins(BinSpec::parse("edges:0,20,100,300,500").edges);
  const ProfileModel model = ProfileModel::from_sums(sums_of(mock, bins));
  auto poly = [](double t) { return 1 + 0.01 * t - 3e-5 * t * t + 1e-8 * t * t * t; };
  const auto ref = per_galaxy(mock, bins, poly);
  const auto got = model.predict(poly);
  for (std::size_t b = 0; b < bins.size(); ++b) EXPECT_NEAR(got[b], ref[b], 1e-12 * std::abs(ref[b]));
}

TEST(ProfileModel, ScaleCutsAndSubsets) {
  const RadialBins bins = RadialBins::paper_default();
  const ProfileModel model = ProfileModel::area_average(bins);
  const auto keep = model.bins_within(49.5, 1e9);  // the paper's 0.2 Mpc cut at z = 0.25
  ASSERT_EQ(keep.size(), 13u);
  EXPECT_EQ(keep.front(), 2u);
  const ProfileModel cut = model.subset(keep);
  ASSERT_EQ(cut.num_bins(), 13u);
  const lensing::NfwLens lens(121.3, 0.14);
  const auto full = model.predict(lens), part = cut.predict(lens);
  for (std::size_t i = 0; i < keep.size(); ++i) EXPECT_DOUBLE_EQ(part[i], full[keep[i]]);
  EXPECT_EQ(model.bins_within_mpc(0.2, INFINITY, 0.25), keep);
  EXPECT_EQ(model.bins_within_mpc(0.0, 1.0, 0.25).size(), 7u);  // 1 Mpc = 247.7″: up to [207, 239)
  EXPECT_THROW(model.bins_within_mpc(0.2, 1.0, 0.0), core::Error);
  EXPECT_THROW(model.subset({}), core::Error);
  EXPECT_THROW(model.subset({15}), core::Error);
  std::vector<double> wrong(3);
  EXPECT_THROW(model.predict(lens, wrong), core::Error);
}

TEST(ProfileModel, ModelFileRoundTrip) {
  const Mock mock = make_mock(5000, 11);
  const RadialBins bins = RadialBins::paper_default();
  const ProfileModel model = ProfileModel::from_sums(sums_of(mock, bins));
  const auto dir = std::filesystem::temp_directory_path() / ("anacal_model_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "p.csv.model").string();
  write_model_csv(path, model, {{"center", "1,2"}});
  EXPECT_THROW(write_model_csv(path, model, {}), core::Error);  // no overwrite
  const ProfileModel back = read_model_csv(path);
  EXPECT_EQ(back.kind(), "galaxies");
  ASSERT_EQ(back.num_bins(), model.num_bins());
  const lensing::NfwLens lens(121.3, 0.14);
  const auto a = model.predict(lens), b = back.predict(lens);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-14 * std::abs(a[i]));
  std::filesystem::remove_all(dir);
}

TEST(ProfileModel, BinsInsideTheCriticalCurveAreNaN) {
  // 1e16 Msun, c = 4: κ(15″) = 1.6, so g_T has its pole inside the first bin.
  const lensing::NfwHalo halo(1e16, 4.0, 0.25, 1.0);
  ASSERT_GT(halo.lens().kappa(15.0), 1.0);
  const RadialBins bins = RadialBins::paper_default();
  const ProfileModel model = ProfileModel::area_average(bins);
  std::vector<double> fast(15), exact(15);
  model.predict(halo.lens(), fast);
  model.predict_exact(halo.lens(), exact);
  for (std::size_t b = 0; b < 15; ++b) {
    const bool singular = !(halo.lens().kappa(bins.lo(b)) < 1.0);
    EXPECT_EQ(std::isnan(fast[b]), singular) << b;
    EXPECT_EQ(std::isnan(exact[b]), singular) << b;
    if (!singular) {
      EXPECT_NEAR(fast[b], exact[b], 1e-8 * std::abs(exact[b])) << b;
    }
  }
  EXPECT_TRUE(std::isnan(fast[0]));
  EXPECT_FALSE(std::isnan(fast[14]));
  // A bin from the centre always holds the pole.
  const ProfileModel centre = ProfileModel::area_average(RadialBins({0, 100}));
  EXPECT_TRUE(std::isnan(centre.predict(lensing::NfwHalo(1e15, 4.0, 0.25, 1.0).lens())[0]));
}

TEST(ProfileModel, EmptyBinIsAnError) {
  Mock mock;
  mock.theta = {20, 30, 100};
  mock.r = {1, 1, 1};
  const RadialBins bins(BinSpec::parse("edges:15,50,80,200").edges);
  try {
    ProfileModel::from_sums(sums_of(mock, bins));
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kFailedPrecondition);
    EXPECT_NE(std::string(e.what()).find("bin 1 [50, 80)"), std::string::npos) << e.what();
  }
  // Left out on request: the model of the bins with sources (as the profile's model file).
  const ProfileModel kept = ProfileModel::from_sums(sums_of(mock, bins), true);
  ASSERT_EQ(kept.num_bins(), 2u);
  EXPECT_EQ(kept.theta_lo(0), 15);
  EXPECT_EQ(kept.theta_lo(1), 80);
}

}  // namespace
}  // namespace anacal::analysis
