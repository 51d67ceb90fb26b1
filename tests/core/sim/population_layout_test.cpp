#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/sim/layout.h"
#include "anacal/sim/population.h"

namespace anacal::sim {
namespace {

// A small deterministic generator for the tests (splitmix64 + Box-Muller).
struct TestRng {
  std::uint64_t state = 12345;
  double uniform() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  double normal() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
  }
};

TEST(CatsimStandIn, ReproducesTheCatalogueStatistics) {
  const CatsimStandIn pop;
  EXPECT_NEAR(pop.density_arcmin2(), 239.3, 1e-9);  // sum of the tabulated counts (catalogue: 238.3)
  TestRng rng;
  const int n = 200000;
  int gold = 0, disk_only = 0, small_bulge = 0, big_bulge = 0, pure_bulge = 0;
  double sum_e2_disk = 0;
  int n_disk = 0;
  for (int i = 0; i < n; ++i) {
    const SourceProfile s = pop.sample(rng);
    ASSERT_GE(s.mag, 20.0);
    ASSERT_LT(s.mag, 28.5);
    ASSERT_NEAR(s.flux(), std::pow(10.0, 0.4 * (30 - s.mag)), 1e-9 * s.flux());
    gold += s.mag < 25.3;
    const double bt = s.bulge_fraction();
    if (bt == 0) {
      ++disk_only;
    } else if (bt <= 0.1) {
      ++small_bulge;
    } else {
      ++big_bulge;
    }
    pure_bulge += bt == 1.0;
    if (s.flux_disk > 0) {
      ASSERT_GE(s.hlr_disk, 0.05);
      ASSERT_LE(s.hlr_disk, 3.0);
      sum_e2_disk += s.e1_disk * s.e1_disk + s.e2_disk * s.e2_disk;
      ++n_disk;
      ASSERT_LE(std::hypot(s.e1_disk, s.e2_disk), 2.0 / 3.0 + 1e-12);  // q >= 0.2
    }
    if (s.flux_bulge > 0 && s.flux_disk > 0) {
      ASSERT_DOUBLE_EQ(s.hlr_bulge, 0.5 * s.hlr_disk);
    }
  }
  // Gold density: the histogram gives 55.4 arcmin^-2 below 25.3 (the spec's catalogue: 53.7).
  EXPECT_NEAR(gold / double(n) * pop.density_arcmin2(), 55.4, 1.0);
  EXPECT_NEAR(disk_only / double(n), 0.698, 0.005);
  EXPECT_NEAR(small_bulge / double(n), 0.199, 0.005);
  EXPECT_NEAR(big_bulge / double(n), 0.103, 0.005);
  EXPECT_NEAR(pure_bulge / double(n), 0.0103, 0.002);
  EXPECT_NEAR(std::sqrt(sum_e2_disk / n_disk / 2), 0.237, 0.002);  // per-component RMS of disks
}

TEST(CatsimStandIn, SizeFollowsTheMagnitudeRelation) {
  const CatsimStandIn pop;
  double u[CatsimStandIn::kUniformsPerSource] = {0.5, 0.5, 0.1, 0, 0, 0.5, 0.5, 0.25, 0.9};
  // normal = 0 gives the median size at that magnitude.
  const SourceProfile s = pop.from_uniforms(u, 0.0);
  EXPECT_NEAR(s.hlr_disk, 0.30 * std::pow(10.0, -0.11 * (s.mag - 25.0)), 1e-12);
  EXPECT_EQ(s.flux_bulge, 0.0);
  // q = 0.6 at beta = 45 degrees: pure e2 = (1 - 0.6)/(1 + 0.6) = 0.25.
  EXPECT_NEAR(s.e1_disk, 0.0, 1e-12);
  EXPECT_NEAR(s.e2_disk, 0.25, 1e-12);
}

TEST(CatsimStandIn, RejectsBadOptions) {
  CatsimStandInOptions o;
  o.p_disk_only = 0.9;
  o.p_small_bulge = 0.2;
  EXPECT_THROW(CatsimStandIn{o}, core::Error);
  o = {};
  o.counts_per_arcmin2 = {0, 0};
  EXPECT_THROW(CatsimStandIn{o}, core::Error);
}

TEST(FixedSource, MatchesDescwlShearSims) {
  const SourceProfile s = fixed_source({});
  EXPECT_NEAR(s.flux_disk, std::pow(10.0, 0.4 * 13), 1e-6);
  EXPECT_EQ(s.hlr_disk, 0.5);
  EXPECT_EQ(s.e1_disk, 0.0);
  FixedOptions bd;
  bd.morphology = FixedMorphology::kBulgeDisk;
  const SourceProfile b = fixed_source(bd);
  EXPECT_DOUBLE_EQ(b.flux_disk, b.flux_bulge);
}

TEST(CatalogPopulation, BuildsSourcesAsXlensDoes) {
  io::Table t;
  t.add("i_ab", std::vector<double>{25.0, 22.0});
  t.add("fluxnorm_bulge", std::vector<double>{0.0, 1.0});
  t.add("fluxnorm_disk", std::vector<double>{2.0, 3.0});
  t.add("fluxnorm_agn", std::vector<double>{0.0, 0.0});
  t.add("a_b", std::vector<double>{0.0, 0.4});
  t.add("b_b", std::vector<double>{0.0, 0.1});
  t.add("a_d", std::vector<double>{0.5, 0.9});
  t.add("b_d", std::vector<double>{0.5, 0.4});
  t.add("pa_bulge", std::vector<double>{0.0, 90.0});
  t.add("pa_disk", std::vector<double>{0.0, 90.0});
  const CatalogPopulation pop(t);
  ASSERT_EQ(pop.size(), 2u);
  EXPECT_NEAR(pop.source(0).flux_disk, 100.0, 1e-9);
  EXPECT_EQ(pop.source(0).flux_bulge, 0.0);
  const SourceProfile& s = pop.source(1);
  EXPECT_NEAR(s.flux(), std::pow(10.0, 0.4 * 8), 1e-6);
  EXPECT_NEAR(s.flux_bulge / s.flux(), 0.25, 1e-12);
  EXPECT_NEAR(s.hlr_disk, 0.6, 1e-12);
  EXPECT_NEAR(s.hlr_bulge, 0.2, 1e-12);
  // pa = 90 deg: elongated along y, so e1 < 0.
  EXPECT_NEAR(s.e1_disk, -(1 - 0.4 / 0.9) / (1 + 0.4 / 0.9), 1e-12);
  EXPECT_NEAR(s.e2_disk, 0.0, 1e-12);
  EXPECT_EQ(pop.index_from_uniform(0.2), 0u);
  EXPECT_EQ(pop.index_from_uniform(0.7), 1u);
}

TEST(CatalogPopulation, MissingColumnIsNamed) {
  io::Table t;
  t.add("i_ab", std::vector<double>{25.0});
  try {
    CatalogPopulation pop(t);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("fluxnorm_bulge"), std::string::npos);
  }
}

TEST(Poisson, MeanAndVarianceForSmallAndLargeMeans) {
  TestRng rng;
  for (double mean : {3.5, 250.0, 77000.0}) {
    const int n = 20000;
    double s = 0, s2 = 0;
    for (int i = 0; i < n; ++i) {
      const double k = static_cast<double>(poisson(mean, rng));
      s += k;
      s2 += k * k;
    }
    const double m = s / n, v = s2 / n - m * m;
    EXPECT_NEAR(m, mean, 5 * std::sqrt(mean / n)) << mean;
    EXPECT_NEAR(v / mean, 1.0, 0.05) << mean;
  }
}

TEST(Layout, RandomFillsTheExtendedSquareAtTheDensity) {
  LayoutOptions o;
  o.nx = o.ny = 1000;
  TestRng rng;
  const auto pos = make_layout(o, rng);
  EXPECT_EQ(sampling_side_pixels(o), 1080);
  const double side = 1080 * 0.2, area = side * side / 3600;
  EXPECT_NEAR(static_cast<double>(pos.size()), 238.3 * area, 5 * std::sqrt(238.3 * area));
  double mx = 0;
  for (const auto& p : pos) mx = std::max({mx, std::fabs(p.dx), std::fabs(p.dy)});
  EXPECT_LE(mx, side / 2);
  EXPECT_GT(mx, 0.99 * side / 2);
}

TEST(Layout, GridAndHexSpacings) {
  LayoutOptions o;
  o.nx = o.ny = 600;
  o.kind = LayoutKind::kGrid;
  TestRng rng;
  const auto grid = make_layout(o, rng);
  const int n_side = static_cast<int>(std::ceil(600 * 1.08) * 0.2 / 12.0);  // 10
  ASSERT_EQ(grid.size(), static_cast<std::size_t>(n_side * n_side));
  EXPECT_NEAR(grid[1].dx - grid[0].dx, 12.0, 0.2 + 1e-12);  // jitter <= 0.5 px each
  EXPECT_NEAR(grid[0].dx, -12.0 * (n_side - 1) / 2.0, 0.1 + 1e-12);
  o.kind = LayoutKind::kHex;
  const auto hex = make_layout(o, rng);
  const double half = std::ceil(600 * 1.08) * 0.2 / 2;
  for (const auto& p : hex) {
    ASSERT_LE(std::fabs(p.dx), half);
    ASSERT_LE(std::fabs(p.dy), half);
  }
  // Hexagonal density: 2 / (sqrt(3) spacing^2) per arcsec^2 within the square, minus edges.
  const double expected = 2 / (std::sqrt(3.0) * 144) * (2 * half) * (2 * half);
  EXPECT_NEAR(static_cast<double>(hex.size()), expected, 0.15 * expected);
}

TEST(Layout, ForcePixelCentre) {
  LayoutOptions o;
  o.nx = o.ny = 200;
  o.force_pixel_center = true;
  TestRng rng;
  for (const auto& p : make_layout(o, rng)) {
    const double x = 99.5 + p.dx / 0.2, y = 99.5 + p.dy / 0.2;
    ASSERT_NEAR(x, std::round(x), 1e-9);
    ASSERT_NEAR(y, std::round(y), 1e-9);
  }
}

TEST(Layout, BadOptionsAreNamed) {
  LayoutOptions o;
  o.pixel_scale = -1;
  TestRng rng;
  EXPECT_THROW(make_layout(o, rng), core::Error);
}

}  // namespace
}  // namespace anacal::sim
