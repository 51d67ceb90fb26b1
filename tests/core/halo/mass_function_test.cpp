#include "anacal/halo/mass_function.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <nlohmann/json.hpp>

#include "anacal/core/error.h"
#include "anacal/halo/cluster_counts.h"
#include "csv_reader.h"

namespace anacal::halo {
namespace {

using testing::lensing_reference;
using testing::read_csv;

const HaloCosmology& planck18() {
  static const HaloCosmology c;
  return c;
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// The contract is 1e-3. With colossus' quad, P(k) and growth splines reproduced, σ(M) matches to
// 2e-8 and the mass function to 3e-7 even at 3e15 Msun/h, where f(σ) ∝ exp(−c/σ²) amplifies σ
// errors ~30-fold.
TEST(Tinker, MassFunctionAndBiasMatchColossus) {
  const auto t = read_csv(lensing_reference("colossus_tinker08_hmf_tinker10_bias.csv"));
  double w200c = 0, w200m = 0, wf = 0, wb = 0;
  for (const auto& row : t.rows) {
    const double z = row[t.index("z")], m = row[t.index("M_Msun_h")];
    const double tol = 1e-3;
    const double n200c = tinker08_dndlnm(planck18(), m, z, "200c");
    const double n200m = tinker08_dndlnm(planck18(), m, z, "200m");
    const double f = tinker08_f_sigma(planck18().sigma_of_mass(m, z), z, delta_mean(planck18(), z, "200c"));
    const double b = tinker10_bias(planck18(), m, z, "200c");
    EXPECT_NEAR(n200c, row[t.index("dndlnM_tinker08_200c_Mpch3")], tol * n200c) << z << " " << m;
    EXPECT_NEAR(n200m, row[t.index("dndlnM_tinker08_200m_Mpch3")], tol * n200m) << z << " " << m;
    EXPECT_NEAR(b, row[t.index("bias_tinker10_200c")], 1e-3 * b) << z << " " << m;
    w200c = std::max(w200c, rel(n200c, row[t.index("dndlnM_tinker08_200c_Mpch3")]));
    w200m = std::max(w200m, rel(n200m, row[t.index("dndlnM_tinker08_200m_Mpch3")]));
    wf = std::max(wf, rel(f, row[t.index("f_sigma_tinker08_200c")]));
    wb = std::max(wb, rel(b, row[t.index("bias_tinker10_200c")]));
    // f(σ) and b(ν) from the reference's own σ and ν isolate the formulas from σ(R).
    EXPECT_NEAR(tinker08_f_sigma(row[t.index("sigma_M")], z, delta_mean(planck18(), z, "200c")),
                row[t.index("f_sigma_tinker08_200c")], 1e-6 * row[t.index("f_sigma_tinker08_200c")]);
    EXPECT_NEAR(tinker10_bias_nu(row[t.index("nu")], delta_mean(planck18(), z, "200c")), row[t.index("bias_tinker10_200c")],
                1e-6 * row[t.index("bias_tinker10_200c")]);
  }
  std::printf("tinker08 200c worst rel %.2e, 200m %.2e, f(sigma) %.2e; tinker10 bias %.2e\n", w200c, w200m, wf, wb);
  EXPECT_LT(w200c, 2e-6);  // what we measure: 2.2e-7
  EXPECT_LT(w200m, 2e-6);
  EXPECT_LT(wf, 2e-6);
  EXPECT_LT(wb, 2e-6);
}

TEST(Tinker, DeltaMeanAndRange) {
  EXPECT_NEAR(delta_mean(planck18(), 0.3, "200m"), 200.0, 1e-12);
  EXPECT_NEAR(delta_mean(planck18(), 0.0, "200c"), 200.0 / 0.3111, 1e-9);
  EXPECT_THROW(tinker08_f_sigma(0.8, 0.0, 150.0), core::Error);
  EXPECT_THROW(tinker08_f_sigma(0.8, 0.0, 4000.0), core::Error);
  EXPECT_THROW(tinker08_dndlnm(planck18(), 0.0, 0.25), core::Error);
  EXPECT_THROW(tinker08_dndlnm(planck18(), 1e14, -0.25), core::Error);
  EXPECT_THROW(tinker10_bias(planck18(), -1.0, 0.25), core::Error);
  EXPECT_THROW(tinker08_dndlnm(planck18(), 1e14, 0.25, "fof"), core::Error);
  // At the table node Δ_m = 200 the parameters are the paper's.
  EXPECT_NEAR(tinker08_f_sigma(1.0, 0.0, 200.0), 0.186 * (std::pow(1.0 / 2.57, -1.47) + 1) * std::exp(-1.19), 1e-14);
}

nlohmann::json counts_reference() {
  std::ifstream in(lensing_reference("colossus_counts_bias.json"));
  if (!in) throw std::runtime_error("cannot open " + lensing_reference("colossus_counts_bias.json"));
  return nlohmann::json::parse(in);
}

void compare_counts(const std::string& key, ClusterCountsSetup setup, double tol) {
  const nlohmann::json ref = counts_reference()["counts_18000deg2"][key];
  setup.lambda_edges = ref["lambda_edges"].get<std::vector<double>>();
  const auto bins = cluster_counts(planck18(), setup);
  ASSERT_EQ(bins.size(), ref["N"].size());
  double wn = 0, wm = 0, wb = 0;
  for (std::size_t i = 0; i < bins.size(); ++i) {
    wn = std::max(wn, rel(bins[i].n_clusters, ref["N"][i].get<double>()));
    wm = std::max(wm, rel(bins[i].mean_m200c_msun_h, ref["mean_M200c_Msun_h"][i].get<double>()));
    wb = std::max(wb, rel(bins[i].mean_bias, ref["mean_bias"][i].get<double>()));
  }
  std::printf("%s: N worst rel %.2e, mean M %.2e, mean bias %.2e\n", key.c_str(), wn, wm, wb);
  EXPECT_LT(wn, tol);
  EXPECT_LT(wm, tol);
  EXPECT_LT(wb, tol);
}

TEST(ClusterCounts, PaperSetupMatchesReference) {
  compare_counts("paper_bins_z0.2_0.85_nz1", ClusterCountsSetup::paper(), 2e-6);  // measured 1e-7
}

TEST(ClusterCounts, OtherSetups) {
  compare_counts("public_notebook_bins_z0.2_0.85_nz1", ClusterCountsSetup::public_notebook(), 2e-6);
  ClusterCountsSetup s = ClusterCountsSetup::paper();
  s.z_max = 1.0;
  compare_counts("paper_bins_z0.2_1.0_nz1", s, 2e-6);
  s.z_shells = 40;
  compare_counts("paper_bins_z0.2_1.0_nz40", s, 2e-6);
}

TEST(ClusterCounts, MeanLambdaOfTableMasses) {
  const nlohmann::json ref = counts_reference()["mean_lambda_table"];
  const MassRichnessRelation rel_;
  for (auto it = ref.begin(); it != ref.end(); ++it) {
    const double m = std::stod(it.key());
    EXPECT_NEAR(rel_.mean_lambda(m), it.value().get<double>(), 1e-10 * it.value().get<double>()) << it.key();
  }
  // 1.1e15 (λ = 205) falls in the paper's [200, 300] bin.
  EXPECT_EQ(richness_bin_index(ClusterCountsSetup::paper().lambda_edges, rel_.mean_lambda(1.1e15)), 5);
  EXPECT_EQ(richness_bin_index(ClusterCountsSetup::paper().lambda_edges, 5.0), -1);
}

TEST(ClusterCounts, BinsAreAdditiveAndProbabilitiesNormalised) {
  const MassRichnessRelation r;
  for (double m : {1e13, 3e14, 2e15}) {
    EXPECT_NEAR(r.bin_probability(m, 1e-30, 1e30), 1.0, 1e-12);
    EXPECT_NEAR(r.bin_probability(m, 10, 20) + r.bin_probability(m, 20, 45), r.bin_probability(m, 10, 45), 1e-15);
  }
  ClusterCountsSetup fine = ClusterCountsSetup::paper(), coarse = fine;
  fine.lambda_edges = {120, 150, 200};
  coarse.lambda_edges = {120, 200};
  const auto f = cluster_counts(planck18(), fine), c = cluster_counts(planck18(), coarse);
  EXPECT_NEAR(f[0].n_clusters + f[1].n_clusters, c[0].n_clusters, 1e-10 * c[0].n_clusters);
  EXPECT_NEAR((f[0].n_clusters * f[0].mean_bias + f[1].n_clusters * f[1].mean_bias) / c[0].n_clusters, c[0].mean_bias,
              1e-10 * c[0].mean_bias);
  // The worked covariance case (docs/design/lensing.md §7.4): N = 360.43, b = 9.249 for [120, 200].
  EXPECT_NEAR(c[0].n_clusters, 360.43, 0.36);
  EXPECT_NEAR(c[0].mean_bias, 9.249, 0.0093);
}

TEST(ClusterCounts, BadSetups) {
  ClusterCountsSetup s = ClusterCountsSetup::paper();
  s.lambda_edges = {10, 5};
  EXPECT_THROW(cluster_counts(planck18(), s), core::Error);
  s = ClusterCountsSetup::paper();
  s.z_max = 0.1;
  EXPECT_THROW(cluster_counts(planck18(), s), core::Error);
  s = ClusterCountsSetup::paper();
  s.area_deg2 = 0;
  EXPECT_THROW(cluster_counts(planck18(), s), core::Error);
  EXPECT_THROW(MassRichnessRelation{}.mean_lambda(0.0), core::Error);
}

}  // namespace
}  // namespace anacal::halo
