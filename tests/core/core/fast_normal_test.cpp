// The vectorised counter-based normal generator (core/fast_normal.h, docs/design/simulation.md
// §1.4): its statistics on 10^7 deviates against their standard errors (moments, a chi-square and
// a KS test against the normal CDF, tail frequencies, correlations within and across streams), its
// agreement with the same formulas through libm, and that deviate i depends only on (key, i).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "anacal/core/fast_normal.h"
#include "anacal/core/random.h"

namespace anacal::core {
namespace {

constexpr std::uint64_t kN = 10'000'000;

const std::vector<double>& deviates() {
  static const std::vector<double> v = [] {
    std::vector<double> out(kN);
    fast_normals(stream_key(2026, 12, 25), 0, kN, out.data());
    return out;
  }();
  return v;
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

TEST(FastNormal, MomentsMatchTheNormalWithinTheirStandardErrors) {
  const auto& z = deviates();
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (const double x : z) {
    const double x2 = x * x;
    s1 += x;
    s2 += x2;
    s3 += x2 * x;
    s4 += x2 * x2;
  }
  const double n = static_cast<double>(kN);
  const double mean = s1 / n, var = s2 / n - mean * mean;
  const double skew = (s3 / n) / std::pow(var, 1.5), kurt = (s4 / n) / (var * var) - 3;
  EXPECT_LT(std::abs(mean), 5 / std::sqrt(n)) << mean;
  EXPECT_LT(std::abs(var - 1), 5 * std::sqrt(2 / n)) << var;
  EXPECT_LT(std::abs(skew), 5 * std::sqrt(6 / n)) << skew;
  EXPECT_LT(std::abs(kurt), 5 * std::sqrt(24 / n)) << kurt;
}

TEST(FastNormal, ChiSquareAndKolmogorovSmirnovAgainstTheNormalCdf) {
  const auto& z = deviates();
  // 200 equiprobable bins: chi-square with 199 degrees of freedom (sd 20).
  constexpr int kBins = 200;
  std::vector<double> counts(kBins, 0.0);
  for (const double x : z) counts[std::min(kBins - 1, static_cast<int>(normal_cdf(x) * kBins))] += 1;
  const double expected = static_cast<double>(kN) / kBins;
  double chi2 = 0;
  for (const double c : counts) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 199 + 5 * 20) << chi2;
  EXPECT_GT(chi2, 199 - 5 * 20) << chi2 << " (too good: not random)";
  // KS on the first 10^6 (sorted): sqrt(n) D < 1.95 at p = 0.001.
  std::vector<double> sample(z.begin(), z.begin() + 1'000'000);
  std::sort(sample.begin(), sample.end());
  double d = 0;
  const double m = static_cast<double>(sample.size());
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const double f = normal_cdf(sample[i]);
    d = std::max({d, f - static_cast<double>(i) / m, static_cast<double>(i + 1) / m - f});
  }
  EXPECT_LT(std::sqrt(m) * d, 1.95) << d;
}

TEST(FastNormal, TailFrequenciesBeyondThreeFourAndFiveSigma) {
  const auto& z = deviates();
  std::uint64_t beyond3 = 0, beyond4 = 0, beyond5 = 0;
  double largest = 0;
  for (const double x : z) {
    const double a = std::abs(x);
    beyond3 += a > 3;
    beyond4 += a > 4;
    beyond5 += a > 5;
    largest = std::max(largest, a);
  }
  const double n = static_cast<double>(kN);
  const auto check = [&](std::uint64_t count, double t) {
    const double p = std::erfc(t / std::sqrt(2.0)), mu = n * p, sd = std::sqrt(n * p * (1 - p));
    EXPECT_LT(std::abs(static_cast<double>(count) - mu), 5 * sd + 1) << "beyond " << t << " sigma: " << count << " vs " << mu;
  };
  check(beyond3, 3);  // expected 26998 (sd 164)
  check(beyond4, 4);  // expected 633 (sd 25)
  check(beyond5, 5);  // expected 5.7 (sd 2.4)
  EXPECT_GE(beyond5, 1u) << "no 5-sigma deviate in 10^7";
  EXPECT_LT(largest, 8.5) << "u >= 2^-52 bounds |z| by sqrt(104 ln 2) = 8.49";
}

double correlation(const double* a, const double* b, std::size_t n, std::size_t stride_a = 1, std::size_t stride_b = 1) {
  double sa = 0, sb = 0, sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = a[i * stride_a], y = b[i * stride_b];
    sa += x;
    sb += y;
    sab += x * y;
    saa += x * x;
    sbb += y * y;
  }
  const double m = static_cast<double>(n);
  return (sab / m - sa / m * sb / m) / std::sqrt((saa / m - sa * sa / (m * m)) * (sbb / m - sb * sb / (m * m)));
}

TEST(FastNormal, NoCorrelationBetweenNeighboursPairMembersOrStreams) {
  const auto& z = deviates();
  const double limit = 5 / std::sqrt(static_cast<double>(kN / 2));
  // Lag 1 overall, within a pair (2p, 2p + 1) and across pairs (2p + 1, 2p + 2).
  EXPECT_LT(std::abs(correlation(z.data(), z.data() + 1, kN - 1)), 5 / std::sqrt(static_cast<double>(kN)));
  EXPECT_LT(std::abs(correlation(z.data(), z.data() + 1, kN / 2, 2, 2)), limit);
  EXPECT_LT(std::abs(correlation(z.data() + 1, z.data() + 2, kN / 2 - 1, 2, 2)), limit);
  // Box-Muller members share the radius: their squares must still be uncorrelated.
  std::vector<double> sq(kN);
  for (std::uint64_t i = 0; i < kN; ++i) sq[i] = z[i] * z[i];
  EXPECT_LT(std::abs(correlation(sq.data(), sq.data() + 1, kN / 2, 2, 2)), limit);
  // Streams of neighbouring keys (seed, rotation, field as the image noise derives them).
  std::vector<double> other(kN);
  fast_normals(stream_key(2026, 12, 26), 0, kN, other.data());
  EXPECT_LT(std::abs(correlation(z.data(), other.data(), kN)), 5 / std::sqrt(static_cast<double>(kN)));
}

TEST(FastNormal, AgreesWithTheSameFormulasThroughLibm) {
  const auto& z = deviates();
  const std::uint64_t key = stream_key(2026, 12, 25);
  double worst = 0;
  for (std::uint64_t p = 0; p < 200'000; ++p) {
    double a, b;
    reference_fast_normal_pair(key, p, a, b);
    worst = std::max({worst, std::abs(a - z[2 * p]) / std::max(1.0, std::abs(a)),
                      std::abs(b - z[2 * p + 1]) / std::max(1.0, std::abs(b))});
  }
  EXPECT_LT(worst, 1e-14);
}

TEST(FastNormal, DeviateIDependsOnlyOnKeyAndI) {
  const auto& z = deviates();
  // Any sub-range, odd or even ends, equals the slice of the whole stream bit for bit.
  for (const auto& [first, count] : std::vector<std::pair<std::uint64_t, std::uint64_t>>{
           {0, 1}, {1, 1}, {1, 2}, {7, 10000}, {8, 9999}, {12345, 8193}, {kN - 3, 3}}) {
    std::vector<double> part(count);
    fast_normals(stream_key(2026, 12, 25), first, count, part.data());
    for (std::uint64_t j = 0; j < count; ++j) ASSERT_EQ(std::memcmp(&part[j], &z[first + j], 8), 0) << first << "+" << j;
  }
  // add_fast_normals adds scale x the same deviates.
  std::vector<double> base(1001, 1.5);
  add_fast_normals(stream_key(2026, 12, 25), 99, base.size(), 0.25, base.data());
  for (std::size_t j = 0; j < base.size(); ++j) ASSERT_EQ(base[j], 1.5 + 0.25 * z[99 + j]);
}

TEST(FastNormal, PinnedValues) {
  // The generator is part of the results: these bits must not change (any machine, any ISA).
  double v[4];
  fast_normals(1, 0, 4, v);
  double a, b;
  reference_fast_normal_pair(1, 0, a, b);
  EXPECT_NEAR(v[0], a, 1e-15);
  EXPECT_NEAR(v[1], b, 1e-15);
  const double pinned[4] = {-0x1.e0616016426cbp-1, -0x1.c791745099c7cp-1, -0x1.1f914674b3a01p+0, 0x1.34c6dd78fcc18p+1};
  for (int i = 0; i < 4; ++i) EXPECT_EQ(v[i], pinned[i]) << i;
}

}  // namespace
}  // namespace anacal::core
