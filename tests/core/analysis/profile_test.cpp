// Tangential components, responses, bins, exact sums, per-bin vs global response, resampling
// errors, files and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <unistd.h>

#include "anacal/analysis/model.h"
#include "anacal/analysis/profile.h"
#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/lensing/nfw.h"
#include "temp_dir.h"

namespace anacal::analysis {
namespace {

using core::ErrorCode;

template <typename F>
ErrorCode code_of(F&& f, std::string* what = nullptr) {
  try {
    f();
  } catch (const core::Error& e) {
    if (what) *what = e.what();
    return e.code();
  }
  return ErrorCode::kOk;
}

TEST(Tangential, GoldenComponentsOnTheAxes) {
  // φ = 0: e_T = −e1, e_X = −e2; φ = 90°: e_T = e1, e_X = e2; φ = 45°: e_T = −e2, e_X = e1.
  auto t = tangential(2, 0, 0.1, 0.02, 1, 1, 1);
  EXPECT_DOUBLE_EQ(t.theta, 2);
  EXPECT_DOUBLE_EQ(t.e_t, -0.1);
  EXPECT_DOUBLE_EQ(t.e_x, -0.02);
  t = tangential(0, 3, 0.1, 0.02, 1, 1, 1);
  EXPECT_DOUBLE_EQ(t.e_t, 0.1);
  EXPECT_DOUBLE_EQ(t.e_x, 0.02);
  t = tangential(1, 1, 0.1, 0.02, 1, 1, 1);
  EXPECT_NEAR(t.e_t, -0.02, 1e-16);
  EXPECT_NEAR(t.e_x, 0.1, 1e-16);
  t = tangential(-1, 1, 0.1, 0.02, 1, 1, 1);  // φ = 135°: sin 2φ = −1
  EXPECT_NEAR(t.e_t, 0.02, 1e-16);
  EXPECT_NEAR(t.e_x, -0.1, 1e-16);
}

TEST(Tangential, ResponseRotation) {
  auto t = tangential(5, 0, 0, 0, 0.6, 0.4, 1);
  EXPECT_DOUBLE_EQ(t.r_t, 0.6);
  EXPECT_DOUBLE_EQ(t.r_x, 0.4);
  t = tangential(5, 5, 0, 0, 0.6, 0.4, 1);
  EXPECT_NEAR(t.r_t, 0.4, 1e-16);
  EXPECT_NEAR(t.r_x, 0.6, 1e-16);
  const double a = std::numbers::pi / 8;  // φ = 22.5°: cos² 2φ = sin² 2φ = 1/2
  t = tangential(std::cos(a), std::sin(a), 0, 0, 0.6, 0.4, 1);
  EXPECT_NEAR(t.r_t, 0.5, 1e-15);
  EXPECT_NEAR(t.r_x, 0.5, 1e-15);
  EXPECT_NEAR(t.r_t + t.r_x, 1.0, 1e-15);
}

// A ring field with the NFW shear pattern γ1 = −g cos 2φ, γ2 = −g sin 2φ as ellipticities.
std::vector<TangentialSource> ring_field(double rot45, const lensing::NfwLens& lens) {
  std::vector<TangentialSource> out;
  for (int r = 0; r < 40; ++r)
    for (int k = 0; k < 37; ++k) {
      const double th = 20 + 12 * r, phi = 2 * std::numbers::pi * (k + 0.3 * r) / 37;
      const double x = th * std::cos(phi), y = th * std::sin(phi);
      const auto v = lens.at(x, y);
      double e1 = v.g1, e2 = v.g2;
      if (rot45) {  // rotate each ellipticity by +45° (spin 2: phase +90°)
        const double t1 = -e2, t2 = e1;
        e1 = t1, e2 = t2;
      }
      out.push_back(tangential(x, y, e1, e2, 1, 1, 1));
    }
  return out;
}

TEST(Profile, NfwShearIsTangentialAndRotatesIntoCross) {
  const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  const RadialBins bins(BinSpec::parse("linear:15:495:5").edges);
  ProfileSums s(bins);
  s.add(ring_field(false, halo.lens()));
  Profile p = estimate_profile({s});
  for (const ProfileBin& b : p.bins) {
    EXPECT_GT(b.g_t, 0.01);
    EXPECT_NEAR(b.g_x, 0, 1e-15);
  }
  ProfileSums r(bins);
  r.add(ring_field(true, halo.lens()));
  const Profile q = estimate_profile({r});
  for (std::size_t b = 0; b < p.bins.size(); ++b) {
    EXPECT_NEAR(q.bins[b].g_t, 0, 1e-15);
    EXPECT_NEAR(q.bins[b].g_x, p.bins[b].g_t, 1e-15);  // +45° moves g_T into +g_X
  }
}

TEST(ExactSum, OrderIndependent) {
  core::Rng rng(5);
  std::vector<double> v;
  for (int i = 0; i < 1000; ++i) v.push_back(std::ldexp(rng.normal(), static_cast<int>(rng.uniform() * 60) - 30));
  ExactSum a, b;
  for (double x : v) a.add(x);
  std::reverse(v.begin(), v.end());
  for (double x : v) b.add(x);
  EXPECT_TRUE(a == b);
  long double ref = 0;
  for (double x : v) ref += x;
  EXPECT_NEAR(a.value(), static_cast<double>(ref), 1e-15 * std::abs(static_cast<double>(ref)) + 1e-18);
  ExactSum c;
  c.add(-2.5);
  EXPECT_EQ(c.value(), -2.5);
  EXPECT_EQ(code_of([&] { c.add(NAN); }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([&] { c.add(1e30); }), ErrorCode::kInvalidArgument);
}

std::vector<TangentialSource> noisy_sources(std::size_t n, std::uint64_t seed, double sigma_e, double g = 0.05) {
  core::Rng rng(seed);
  std::vector<TangentialSource> out;
  for (std::size_t i = 0; i < n; ++i) {
    TangentialSource t;
    t.theta = std::sqrt(15.0 * 15.0 + rng.uniform() * (495.0 * 495.0 - 15.0 * 15.0));
    t.r_t = 0.5 + 0.1 * rng.normal();
    t.r_x = 0.5 + 0.1 * rng.normal();
    t.e_t = t.r_t * g * 30 / t.theta + sigma_e * rng.normal();
    t.e_x = sigma_e * rng.normal();
    t.w = 1;
    out.push_back(t);
  }
  return out;
}

TEST(ProfileSums, HalvesAndPairsAddExactly) {
  const auto src = noisy_sources(20000, 1, 0.2);
  const RadialBins bins = RadialBins::paper_default();
  ProfileSums whole(bins), a(bins), b(bins);
  whole.add(src);
  for (std::size_t i = 0; i < src.size(); ++i) (i % 3 == 0 ? a : b).add(src[i]);
  EXPECT_TRUE(a + b == whole);
  EXPECT_TRUE(b + a == whole);
  EXPECT_TRUE(whole - a == b);
  // Order of the sources does not matter either.
  auto shuffled = src;
  std::reverse(shuffled.begin(), shuffled.end());
  ProfileSums rev(bins);
  rev.add(shuffled);
  EXPECT_TRUE(rev == whole);
  // Different grids or bins do not combine.
  ModelGridOptions other;
  other.nodes_per_subbin = 4;
  EXPECT_EQ(code_of([&] { whole += ProfileSums(bins, other); }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([&] { whole += ProfileSums(RadialBins({1, 2})); }), ErrorCode::kInvalidArgument);
}

TEST(Profile, PerBinResponseVersusGlobalResponse) {
  // Noiseless mock: e_T = R_T g_T(θ) with R_T rising 15% toward the centre (magnification).
  const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  core::Rng rng(9);
  const RadialBins bins = RadialBins::paper_default();
  ProfileSums s(bins);
  for (int i = 0; i < 50000; ++i) {
    TangentialSource t;
    t.theta = std::sqrt(15.0 * 15.0 + rng.uniform() * (495.0 * 495.0 - 15.0 * 15.0));
    t.r_t = t.r_x = 0.45 * (1 + 0.15 * std::exp(-(t.theta - 15) / 80.0)) * (1 + 0.2 * rng.normal());
    t.e_t = t.r_t * halo.lens().radial(t.theta).g_t;
    t.w = 1;
    s.add(t);
  }
  const Profile p = estimate_profile({s});
  const auto model = ProfileModel::from_sums(s).predict(halo.lens());
  double r_all = 0;
  std::int64_t n_all = 0;
  for (std::size_t b = 0; b < bins.size(); ++b) r_all += s.bin(b).r_t.value(), n_all += s.bin(b).count;
  for (std::size_t b = 0; b < bins.size(); ++b) {
    // The per-bin estimate is the response-weighted model exactly; the global one is off by
    // ⟨R_T⟩_b / ⟨R_T⟩ (about +9% in the first bin, −1% in the last here).
    EXPECT_NEAR(p.bins[b].g_t, model[b], 2e-7 * model[b]) << b;
    const double expected_bias = (s.bin(b).r_t.value() / s.bin(b).count) / (r_all / n_all);
    EXPECT_NEAR(p.bins[b].g_t_global / p.bins[b].g_t, expected_bias, 1e-12) << b;
  }
  EXPECT_GT(p.bins[0].g_t_global / p.bins[0].g_t - 1, 0.05);
  EXPECT_LT(p.bins[14].g_t_global / p.bins[14].g_t - 1, -0.005);
}

// χ² with shape-noise weights (σ_b² ∝ 1/n_b) minimised over log10 M at fixed c by golden section.
double fit_log10_mass(const std::vector<double>& g, const std::vector<double>& n, const ProfileModel& model, double c) {
  auto chi2 = [&](double lm) {
    const lensing::NfwHalo halo(std::pow(10.0, lm), c, 0.25, 1.0);
    const auto m = model.predict(halo.lens());
    double s = 0;
    for (std::size_t b = 0; b < g.size(); ++b) s += n[b] * (m[b] - g[b]) * (m[b] - g[b]);
    return s;
  };
  double a = 14.0, b = 16.0;
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - r * (b - a), x2 = a + r * (b - a), f1 = chi2(x1), f2 = chi2(x2);
  while (b - a > 1e-10) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - r * (b - a), f1 = chi2(x1);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + r * (b - a), f2 = chi2(x2);
    }
  }
  return 0.5 * (a + b);
}

TEST(Profile, GlobalResponseBiasesTheMass) {
  // The paper's point (docs/design/lensing.md §3): ⟨R_T⟩ rising ~15% toward the centre biases a mass fitted
  // with a global response by a few per cent; the per-bin response recovers it.
  const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  core::Rng rng(21);
  const RadialBins bins = RadialBins::paper_default();
  ProfileSums s(bins);
  for (int i = 0; i < 100000; ++i) {
    TangentialSource t;
    t.theta = std::sqrt(15.0 * 15.0 + rng.uniform() * (495.0 * 495.0 - 15.0 * 15.0));
    t.r_t = 0.45 * (1 + 0.15 * std::exp(-(t.theta - 15) / 100.0)) * (1 + 0.2 * rng.normal());
    t.e_t = t.r_t * halo.lens().radial(t.theta).g_t;
    s.add(t);
  }
  const Profile p = estimate_profile({s});
  const ProfileModel model = ProfileModel::from_sums(s);
  std::vector<double> g, gg, n;
  for (const ProfileBin& b : p.bins) g.push_back(b.g_t), gg.push_back(b.g_t_global), n.push_back(b.n_sources);
  const double per_bin = std::pow(10.0, fit_log10_mass(g, n, model, 3.95)) / 1e15 - 1;
  const double global = std::pow(10.0, fit_log10_mass(gg, n, model, 3.95)) / 1e15 - 1;
  std::printf("mass bias: per-bin response %.2e, global response %+.4f\n", per_bin, global);
  EXPECT_LT(std::abs(per_bin), 1e-5);
  EXPECT_GT(std::abs(global), 0.01);
}

TEST(Profile, JackknifeOfIdenticalCataloguesIsZero) {
  const auto src = noisy_sources(5000, 2, 0.3);
  ProfileSums s;
  s.add(src);
  const Profile p = estimate_profile({s, s, s, s}, ErrorOptions::parse("jackknife"));
  for (const ProfileBin& b : p.bins) {
    EXPECT_EQ(b.g_t_err, 0.0);
    EXPECT_EQ(b.g_x_err, 0.0);
  }
  const Profile q = estimate_profile({s, s, s}, ErrorOptions::parse("bootstrap:50"));
  for (const ProfileBin& b : q.bins) EXPECT_NEAR(b.g_t_err, 0.0, 1e-15);
}

TEST(Profile, ResamplingErrorsMatchTheKnownScatter) {
  // 200 catalogues of 1000 sources, σ_e = 0.25 and R ≈ 0.5: σ(g_b) ≈ σ_e / (R √N_b) from the
  // shape noise of the stack, which the shape-noise formula gives directly.
  std::vector<ProfileSums> parts;
  const RadialBins bins(BinSpec::parse("linear:15:495:4").edges);
  for (int k = 0; k < 200; ++k) {
    ProfileSums s(bins);
    s.add(noisy_sources(1000, 100 + k, 0.25));
    parts.push_back(s);
  }
  const Profile shape = estimate_profile(parts, ErrorOptions::parse("shape"));
  const Profile jk = estimate_profile(parts, ErrorOptions::parse("jackknife"));
  const Profile bs = estimate_profile(parts, ErrorOptions::parse("bootstrap:400", 3));
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const double expected = 0.25 / std::sqrt(static_cast<double>(shape.bins[b].n_sources)) / shape.bins[b].r_t;
    EXPECT_NEAR(shape.bins[b].g_t_err, expected, 0.02 * expected) << b;
    // Error of a variance estimate from 200 groups: ~1/√400 = 5% in σ.
    EXPECT_NEAR(jk.bins[b].g_t_err, expected, 0.2 * expected) << b;
    EXPECT_NEAR(bs.bins[b].g_t_err, expected, 0.2 * expected) << b;
    EXPECT_NEAR(jk.bins[b].g_x_err, expected, 0.2 * expected) << b;
  }
  // Covariance symmetric, diagonal = err², off-diagonals small for independent bins.
  const std::size_t n = bins.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      EXPECT_DOUBLE_EQ(jk.cov_t[i * n + j], jk.cov_t[j * n + i]);
      if (i != j) {
        EXPECT_LT(std::abs(jk.cov_t[i * n + j]), 0.3 * jk.bins[i].g_t_err * jk.bins[j].g_t_err);
      }
    }
  // Seeded: the same seed gives the same bootstrap.
  const Profile bs2 = estimate_profile(parts, ErrorOptions::parse("bootstrap:400", 3));
  EXPECT_EQ(bs.bins[0].g_t_err, bs2.bins[0].g_t_err);
  const Profile bs3 = estimate_profile(parts, ErrorOptions::parse("bootstrap:400", 4));
  EXPECT_NE(bs.bins[0].g_t_err, bs3.bins[0].g_t_err);
}

TEST(Bins, DefaultsSpecsAndUnits) {
  const RadialBins d = RadialBins::paper_default();
  ASSERT_EQ(d.size(), 15u);
  for (std::size_t i = 0; i <= 15; ++i) EXPECT_DOUBLE_EQ(d.edges()[i], 15.0 + 32.0 * i);
  EXPECT_EQ(d.find(15.0), 0);
  EXPECT_EQ(d.find(46.999), 0);
  EXPECT_EQ(d.find(47.0), 1);
  EXPECT_EQ(d.find(495.0), -1);
  EXPECT_EQ(d.find(14.9), -1);
  EXPECT_EQ(d.find(NAN), -1);
  const BinSpec log = BinSpec::parse("log:10:1000:2");
  ASSERT_EQ(log.edges.size(), 3u);
  EXPECT_NEAR(log.edges[1], 100.0, 1e-12);
  EXPECT_EQ(BinSpec::parse("edges:0, 10,20.5").edges, (std::vector<double>{0, 10, 20.5}));
  // 0.2 Mpc at z = 0.25 is 49.54″ (1″ = 4.037052 kpc, docs/design/lensing.md §1.3).
  const RadialBins mpc = RadialBins::from_spec(BinSpec::parse("edges:0.2,2.0"), BinUnit::kMpc, 0.25);
  EXPECT_NEAR(mpc.lo(0), 200.0 / 4.037052, 1e-3);
  EXPECT_EQ(code_of([] { RadialBins::from_spec(BinSpec::parse("edges:0.2,2"), BinUnit::kMpc); }), ErrorCode::kInvalidArgument);
  for (const char* bad : {"linear:15:495", "log:0:10:5", "edges:3,2", "foo:1:2:3", "linear:a:b:c", "edges:", "edges:5",
                          "linear:15:495:0", "linear:15:495:2.5", "linear:-1:5:2", "15:495:15", "edges:1,inf"}) {
    std::string what;
    EXPECT_EQ(code_of([&] { BinSpec::parse(bad); }, &what), ErrorCode::kInvalidArgument) << bad;
    EXPECT_NE(what.find(bad), std::string::npos) << what;
  }
  EXPECT_EQ(code_of([] { parse_bin_unit("deg"); }), ErrorCode::kInvalidArgument);
}

TEST(Profile, BadInputs) {
  EXPECT_EQ(code_of([] { ErrorOptions::parse("bootstrap:1"); }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([] { ErrorOptions::parse("jack"); }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([] { ErrorOptions::parse("bootstrap:"); }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([] { estimate_profile({}); }), ErrorCode::kInvalidArgument);
  ProfileSums s;
  s.add(noisy_sources(3000, 4, 0.2));
  EXPECT_EQ(code_of([&] { estimate_profile({s}, ErrorOptions::parse("jackknife")); }), ErrorCode::kInvalidArgument);
  // An empty bin is a row of NaN with n = 0, listed in empty_bins; the other bins are the
  // numbers they are without it, and its covariance row and column are NaN.
  ProfileSums e(RadialBins({15, 47, 600, 700}));
  e.add(noisy_sources(3000, 4, 0.2));
  ProfileSums filled(RadialBins({15, 47, 600}));
  filled.add(noisy_sources(3000, 4, 0.2));
  const Profile pe = estimate_profile({e});
  const Profile pf = estimate_profile({filled});
  ASSERT_EQ(pe.bins.size(), 3u);
  EXPECT_EQ(pe.empty_bins, std::vector<std::size_t>{2});
  EXPECT_EQ(pe.bins[2].n_sources, 0);
  EXPECT_TRUE(std::isnan(pe.bins[2].g_t) && std::isnan(pe.bins[2].g_t_err) && std::isnan(pe.bins[2].theta_mean));
  EXPECT_EQ(pe.bins[2].theta_lo, 600);
  for (std::size_t b = 0; b < 2; ++b) {
    EXPECT_EQ(pe.bins[b].g_t, pf.bins[b].g_t);
    EXPECT_EQ(pe.bins[b].g_t_err, pf.bins[b].g_t_err);
    EXPECT_EQ(pe.bins[b].g_t_global, pf.bins[b].g_t_global);
  }
  EXPECT_TRUE(std::isnan(pe.cov_t[2 * 3 + 2]));
  // Every bin empty is still an error.
  ProfileSums none(RadialBins({600, 700}));
  none.add(noisy_sources(300, 4, 0.2));
  std::string what;
  EXPECT_EQ(code_of([&] { estimate_profile({none}); }, &what), ErrorCode::kFailedPrecondition);
  EXPECT_NE(what.find("no bin has sources"), std::string::npos) << what;
  // A catalogue holding all sources of a bin empties that bin in its jackknife sample.
  ProfileSums only(RadialBins({15, 47, 79}));
  ProfileSums rest(RadialBins({15, 47, 79}));
  TangentialSource a;
  a.theta = 20, a.r_t = 1;
  only.add(a);
  rest.add(a);
  a.theta = 60;
  only.add(a);
  EXPECT_EQ(code_of([&] { estimate_profile({only, rest}, ErrorOptions::parse("jackknife")); }, &what),
            ErrorCode::kFailedPrecondition);
  EXPECT_NE(what.find("jackknife"), std::string::npos) << what;
}

io::Table fpfs_table(const std::vector<double>& x, const std::vector<double>& y) {
  io::Table t;
  const std::size_t n = x.size();
  t.add("y", y);
  t.add("x", x);
  t.add("fpfs_e1", std::vector<double>(n, 0.2));
  t.add("fpfs_de1_dg1", std::vector<double>(n, 0.8));
  t.add("fpfs_e2", std::vector<double>(n, -0.1));
  t.add("fpfs_de2_dg2", std::vector<double>(n, 0.7));
  t.add("fpfs_w", std::vector<double>(n, 0.5));
  t.add("fpfs_dw_dg1", std::vector<double>(n, 0.3));
  t.add("fpfs_dw_dg2", std::vector<double>(n, -0.2));
  t.header().set("PIXSCALE", 0.2);
  return t;
}

TEST(SourceColumns, FromCatalogueTable) {
  io::Table t = fpfs_table({10, 20, 30}, {5, 6, 7});
  const SourceColumns s = SourceColumns::from_table(t, "cat.fits");
  EXPECT_DOUBLE_EQ(s.pixel_scale, 0.2);
  EXPECT_DOUBLE_EQ(s.we1[0], 0.1);
  EXPECT_DOUBLE_EQ(s.we2[0], -0.05);
  EXPECT_DOUBLE_EQ(s.r11[0], 0.3 * 0.2 + 0.5 * 0.8);  // both terms of R_ii
  EXPECT_DOUBLE_EQ(s.r22[0], -0.2 * -0.1 + 0.5 * 0.7);
  EXPECT_DOUBLE_EQ(SourceColumns::from_table(t, "cat.fits", 0.168).pixel_scale, 0.168);
  const auto ts = tangential_sources(s, {10, 0});
  EXPECT_NEAR(ts[0].theta, 1.0, 1e-15);  // 5 pixels straight up: φ = 90°
  EXPECT_NEAR(ts[0].e_t, 0.1, 1e-15);
  EXPECT_NEAR(ts[0].r_t, s.r11[0], 1e-15);

  std::string what;
  io::Table missing;
  missing.add("x", std::vector<double>{1});
  EXPECT_EQ(code_of([&] { SourceColumns::from_table(missing, "bad.fits"); }, &what), ErrorCode::kInvalidArgument);
  EXPECT_NE(what.find("bad.fits"), std::string::npos);
  EXPECT_NE(what.find("'y'"), std::string::npos) << what;
  io::Table noscale = fpfs_table({1}, {1});
  noscale.header() = io::Header();
  EXPECT_EQ(code_of([&] { SourceColumns::from_table(noscale, "n.fits"); }, &what), ErrorCode::kInvalidArgument);
  EXPECT_NE(what.find("PIXSCALE"), std::string::npos) << what;
  EXPECT_EQ(code_of([&] { SourceColumns::from_table(t, "c", -1.0); }), ErrorCode::kInvalidArgument);
  io::Table nan = fpfs_table({1, NAN}, {1, 2});
  EXPECT_EQ(code_of([&] { SourceColumns::from_table(nan, "nan.fits"); }, &what), ErrorCode::kInvalidArgument);
  EXPECT_NE(what.find("row 1"), std::string::npos) << what;

  // Centre checks: the image size when known, else the extent of the sources.
  EXPECT_EQ(code_of([&] { check_center(s, {100, 6}); }, &what), ErrorCode::kInvalidArgument);
  EXPECT_NE(what.find("outside"), std::string::npos) << what;
  EXPECT_EQ(code_of([&] { check_center(s, {100, 6}, true); }), ErrorCode::kOk);
  EXPECT_EQ(code_of([&] { check_center(s, {20, 6}); }), ErrorCode::kOk);
  t.header().set("IMAGENX", 200);
  t.header().set("IMAGENY", 100);
  const SourceColumns sized = SourceColumns::from_table(t, "cat.fits");
  EXPECT_EQ(code_of([&] { check_center(sized, {150, 50}); }), ErrorCode::kOk);
  EXPECT_EQ(code_of([&] { check_center(sized, {150, 100}); }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([&] { check_center(sized, {NAN, 1}, true); }), ErrorCode::kInvalidArgument);
}

TEST(SourceColumns, SectorsAddUpAndGiveJackknifeErrors) {
  // An isotropic noisy field on a 5000² grid: sector sums add up exactly to the catalogue's, and
  // a 16-sector jackknife error agrees with the shape-noise error.
  core::Rng rng(31);
  const std::size_t n = 60000;
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = rng.uniform() * 5000, y[i] = rng.uniform() * 5000;
  io::Table t = fpfs_table(x, y);
  std::vector<double> e1(n), e2(n);
  for (std::size_t i = 0; i < n; ++i) e1[i] = 0.25 * rng.normal(), e2[i] = 0.25 * rng.normal();
  t.columns()[2].data = e1;
  t.columns()[4].data = e2;
  const SourceColumns s = SourceColumns::from_table(t, "field");
  const RadialBins bins(BinSpec::parse("linear:15:495:5").edges);
  const auto sectors = catalogue_sector_sums(s, {2499.5, 2499.5}, bins, 16);
  ASSERT_EQ(sectors.size(), 16u);
  EXPECT_TRUE(total(sectors) == catalogue_sums(s, {2499.5, 2499.5}, bins));
  const Profile jk = estimate_profile(sectors, ErrorOptions::parse("jackknife"));
  const Profile sh = estimate_profile(sectors, ErrorOptions::parse("shape"));
  for (std::size_t b = 0; b < bins.size(); ++b) {
    EXPECT_GT(jk.bins[b].g_t_err, 0.5 * sh.bins[b].g_t_err) << b;
    EXPECT_LT(jk.bins[b].g_t_err, 1.6 * sh.bins[b].g_t_err) << b;
  }
  EXPECT_EQ(code_of([&] { catalogue_sector_sums(s, {2499.5, 2499.5}, bins, 0); }), ErrorCode::kInvalidArgument);
}

using anacal::testing::TempDir;  // tests/support/temp_dir.h

TEST(ProfileFiles, ProfileAndCovarianceRoundTrip) {
  TempDir dir;
  std::vector<ProfileSums> parts;
  for (int k = 0; k < 5; ++k) {
    ProfileSums s;
    s.add(noisy_sources(2000, 50 + k, 0.2));
    parts.push_back(s);
  }
  const Profile p = estimate_profile(parts, ErrorOptions::parse("jackknife"));
  const std::string path = dir.file("profile.csv");
  write_profile_csv(path, p, {{"center_x", "100.5"}, {"z_lens", "0.25"}});
  EXPECT_EQ(code_of([&] { write_profile_csv(path, p, {}); }), ErrorCode::kAlreadyExists);
  write_profile_csv(path, p, {{"center_x", "100.5"}}, true);
  const CsvTable t = read_csv_table(path);
  EXPECT_EQ(t.meta.at("center_x"), "100.5");
  EXPECT_EQ(t.meta.at("error_method"), "jackknife");
  EXPECT_EQ(t.meta.at("resampling_units"), "5");
  ASSERT_EQ(t.rows.size(), 15u);
  const auto g = t.column("g_t"), err = t.column("g_t_err"), n = t.column("n_sources");
  for (std::size_t b = 0; b < 15; ++b) {
    EXPECT_EQ(g[b], p.bins[b].g_t);  // 17 digits round-trip
    EXPECT_EQ(err[b], p.bins[b].g_t_err);
    EXPECT_EQ(n[b], static_cast<double>(p.bins[b].n_sources));
  }
  EXPECT_EQ(code_of([&] { t.column("sigma_x"); }), ErrorCode::kInvalidArgument);

  const std::string cov = dir.file("cov.csv");
  write_covariance_csv(cov, {15, p.cov_t, {}}, {{"method", "jackknife"}});
  const Covariance c = read_covariance_csv(cov, 15);
  EXPECT_EQ(c.values, p.cov_t);
  std::string what;
  EXPECT_EQ(code_of([&] { read_covariance_csv(cov, 14); }, &what), ErrorCode::kInvalidArgument);
  EXPECT_NE(what.find("the covariance has 15 rows, the profile has 14 bins"), std::string::npos) << what;
  EXPECT_EQ(c.meta.front(), (std::pair<std::string, std::string>("method", "jackknife")));
  {
    std::ofstream f(dir.file("ragged.csv"));
    f << "# a comment\n1,0\n0\n";
  }
  EXPECT_EQ(code_of([&] { read_covariance_csv(dir.file("ragged.csv")); }, &what), ErrorCode::kInvalidArgument);
  EXPECT_NE(what.find("ragged.csv:3"), std::string::npos) << what;
  {
    std::ofstream f(dir.file("rect.csv"));
    f << "1,0,0\n0,1,0\n";
  }
  EXPECT_EQ(code_of([&] { read_covariance_csv(dir.file("rect.csv")); }), ErrorCode::kInvalidArgument);
  {
    std::ofstream f(dir.file("word.csv"));
    f << "1,x\n0,1\n";
  }
  EXPECT_EQ(code_of([&] { read_covariance_csv(dir.file("word.csv")); }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([&] { read_covariance_csv(dir.file("none.csv")); }), ErrorCode::kNotFound);
  EXPECT_EQ(code_of([&] { read_csv_table(dir.file("none.csv")); }), ErrorCode::kNotFound);
}

TEST(ProfileFiles, SumsFilesRoundTripExactly) {
  TempDir dir;
  std::vector<ProfileSums> parts;
  for (int k = 0; k < 3; ++k) {
    ProfileSums s;
    s.add(noisy_sources(3000, 70 + k, 0.2));
    parts.push_back(s);
  }
  const std::string path = dir.file("a.sums");
  write_sums_file(path, parts, {"a", "b", "c"}, {{"center_x", "1"}});
  EXPECT_EQ(code_of([&] { write_sums_file(path, parts, {"a", "b", "c"}, {}); }), ErrorCode::kAlreadyExists);
  EXPECT_EQ(code_of([&] { write_sums_file(dir.file("x.sums"), parts, {"a"}, {}); }), ErrorCode::kInvalidArgument);
  const SumsFile back = read_sums_file(path);
  ASSERT_EQ(back.units.size(), 3u);
  EXPECT_EQ(back.names, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(back.meta.at("center_x"), "1");
  for (std::size_t k = 0; k < 3; ++k) EXPECT_TRUE(back.units[k] == parts[k]) << k;
  EXPECT_TRUE(total(back.units) == total(parts));
  // Negative sums survive (two's complement).
  ExactSum neg;
  neg.add(-1.25e-7);
  EXPECT_TRUE(ExactSum::from_hex(neg.to_hex()) == neg);
  EXPECT_EQ(code_of([] { ExactSum::from_hex("12"); }), ErrorCode::kInvalidArgument);
  // A corrupt record names its line.
  {
    std::ifstream in(path);
    std::ofstream out(dir.file("bad.sums"));
    std::string line;
    int n = 0;
    while (std::getline(in, line)) out << (++n == 12 ? "bin,0,1,zz" : line) << '\n';
  }
  std::string what;
  EXPECT_EQ(code_of([&] { read_sums_file(dir.file("bad.sums")); }, &what), ErrorCode::kInvalidArgument);
  EXPECT_NE(what.find("bad.sums:12"), std::string::npos) << what;
}

}  // namespace
}  // namespace anacal::analysis
