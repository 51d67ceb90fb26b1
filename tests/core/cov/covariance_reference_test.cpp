// The g_T covariance of richness [120, 200] against the reference (docs/design/lensing.md §7.4):
// cov_gT_independent_lam120_200{.json,_paperformula.csv}. Production settings throughout.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "anacal/cov/gaussian_covariance.h"

namespace anacal::cov {
namespace {

const std::string kDir = std::string(ANACAL_REFERENCE_DIR) + "/lensing/";

const nlohmann::json& reference() {
  static const nlohmann::json j = [] {
    std::ifstream f(kDir + "cov_gT_independent_lam120_200.json");
    return nlohmann::json::parse(f);
  }();
  return j;
}

std::vector<double> ref_vector(const nlohmann::json& j) { return j.get<std::vector<double>>(); }

std::vector<std::vector<double>> reference_matrix() {
  std::ifstream f(kDir + "cov_gT_independent_lam120_200_paperformula.csv");
  std::vector<std::vector<double>> m;
  std::string line, field;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    m.emplace_back();
    while (std::getline(ss, field, ',')) m.back().push_back(std::stod(field));
  }
  return m;
}

CovarianceConfig config_with_reference_counts(Variant variant) {
  CovarianceConfig c;
  c.variant = variant;
  c.n_clusters = reference()["N_clusters"].get<double>();
  c.mean_bias = reference()["mean_bias"].get<double>();
  return c;
}

const CovarianceResult& paper_result() {
  static const CovarianceResult r = gaussian_covariance(config_with_reference_counts(Variant::kPaper));
  return r;
}

const CovarianceResult& codelike_result() {
  static const CovarianceResult r = gaussian_covariance(config_with_reference_counts(Variant::kCodelike));
  return r;
}

double diag(const std::vector<double>& m, std::size_t n, std::size_t i) { return m[i * n + i]; }

TEST(CovarianceReference, Inputs) {
  const CovarianceResult& r = paper_result();
  ASSERT_EQ(r.n, 15u);
  // The reference divides by 41253 deg² (the rounded sphere); we use the exact 41252.96.
  EXPECT_NEAR(r.f_sky / reference()["fsky"].get<double>(), 1.0, 2e-6);
  EXPECT_NEAR(r.n_h_per_sr / reference()["n_h_per_sr"].get<double>(), 1.0, 2e-6);
  EXPECT_NEAR(r.n_s_per_sr / reference()["n_s_per_sr"].get<double>(), 1.0, 1e-12);
  const auto edges = ref_vector(reference()["theta_edges_arcsec"]);
  ASSERT_EQ(r.edges_arcsec.size(), edges.size());
  for (std::size_t i = 0; i < edges.size(); ++i) EXPECT_NEAR(r.edges_arcsec[i], edges[i], 1e-9);
  EXPECT_FALSE(r.counts_from_halo);
}

TEST(CovarianceReference, ShapeNoiseTermIsAnalyticAndDiagonal) {
  const CovarianceResult& r = paper_result();
  const auto analytic = ref_vector(reference()["sigma_analytic_shape_shot_only"]);
  const auto numeric = ref_vector(reference()["sigma_diag"]["shot_x_shape"]);
  for (std::size_t i = 0; i < r.n; ++i) {
    const double a = M_PI * std::pow(r.edges_arcsec[i + 1] * M_PI / 648000, 2) - M_PI * std::pow(r.edges_arcsec[i] * M_PI / 648000, 2);
    const double expected = 0.09 / (r.n_clusters * r.n_s_per_sr * a);
    EXPECT_NEAR(diag(r.terms[kShotShape], r.n, i) / expected, 1.0, 1e-13) << i;
    EXPECT_NEAR(std::sqrt(diag(r.terms[kShotShape], r.n, i)) / analytic[i], 1.0, 1e-9) << i;
    // The reference integrated this term numerically, 1e-4 low in σ.
    EXPECT_NEAR(std::sqrt(diag(r.terms[kShotShape], r.n, i)) / numeric[i], 1.0, 2e-4) << i;
    for (std::size_t j = 0; j < r.n; ++j) {
      if (j != i) {
        EXPECT_EQ(r.terms[kShotShape][i * r.n + j], 0.0);
      }
    }
  }
}

TEST(CovarianceReference, EachLssTermDiagonal) {
  const CovarianceResult& r = paper_result();
  for (Term t : {kHaloShape, kShotKappa, kHaloKappa, kCrossSquared}) {
    const auto ref = ref_vector(reference()["sigma_diag"][std::string(term_name(t))]);
    for (std::size_t i = 0; i < r.n; ++i)
      EXPECT_NEAR(std::sqrt(diag(r.terms[t], r.n, i)) / ref[i], 1.0, 3e-4) << term_name(t) << " bin " << i;
  }
}

TEST(CovarianceReference, TotalSigmaAndMatrixDiagonal) {
  const CovarianceResult& r = paper_result();
  const auto sigma = r.sigma();
  const auto ref = ref_vector(reference()["sigma_total_paper_formula"]);
  const auto m = reference_matrix();
  ASSERT_EQ(m.size(), r.n);
  for (std::size_t i = 0; i < r.n; ++i) {
    EXPECT_NEAR(sigma[i] / ref[i], 1.0, 1e-3) << i;
    EXPECT_NEAR(r(i, i) / m[i][i], 1.0, 1e-2) << i;
    EXPECT_NEAR(r(i, i) / m[i][i], 1.0, 5e-4) << i;  // achieved: 2e-4 (the reference's numeric noise term)
  }
}

TEST(CovarianceReference, CorrelationRows) {
  const CovarianceResult& r = paper_result();
  const auto s = r.sigma();
  const auto row0 = ref_vector(reference()["corr_total_paper_formula_row0"]);
  const auto row14 = ref_vector(reference()["corr_total_paper_formula_row14"]);
  const auto m = reference_matrix();
  for (std::size_t j = 0; j < r.n; ++j) {
    // Off the diagonal only the LSS terms remain; the reference also carries a small leak of its
    // numerically integrated shape noise between adjacent bins (1e-4 in the correlation).
    EXPECT_NEAR(r(0, j) / (s[0] * s[j]), row0[j], 1.5e-4) << j;
    EXPECT_NEAR(r(14, j) / (s[14] * s[j]), row14[j], 1.5e-4) << j;
    // Away from the diagonal's neighbours the covariance itself agrees to 1e-3.
    if (j >= 2 && j <= 12) {
      EXPECT_NEAR(r(14, j) / m[14][j], 1.0, 1e-3) << j;
    }
  }
}

TEST(CovarianceReference, SymmetricPositiveDefinite) {
  const CovarianceResult& r = paper_result();
  const std::size_t n = r.n;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) EXPECT_EQ(r(i, j), r(j, i));
  // Cholesky: every pivot positive.
  std::vector<double> l(r.total);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t p = 0; p < k; ++p) l[k * n + k] -= l[k * n + p] * l[k * n + p];
    ASSERT_GT(l[k * n + k], 0.0) << k;
    l[k * n + k] = std::sqrt(l[k * n + k]);
    for (std::size_t i = k + 1; i < n; ++i) {
      for (std::size_t p = 0; p < k; ++p) l[i * n + k] -= l[i * n + p] * l[k * n + p];
      l[i * n + k] /= l[k * n + k];
    }
  }
}

TEST(CovarianceReference, CodelikeVariant) {
  const CovarianceResult& r = codelike_result();
  EXPECT_EQ(r.z_kappa_min, 0.1);
  const auto ref = ref_vector(reference()["sigma_total_codelike"]);
  const auto kk = ref_vector(reference()["sigma_diag"]["shot_x_Ckk_zmin0.1"]);
  const auto hk = ref_vector(reference()["sigma_diag"]["Chh_x_Ckk_zmin0.1"]);
  const auto s = r.sigma();
  for (std::size_t i = 0; i < r.n; ++i) {
    EXPECT_NEAR(s[i] / ref[i], 1.0, 1e-3) << i;
    EXPECT_NEAR(std::sqrt(diag(r.terms[kShotKappa], r.n, i)) / kk[i], 1.0, 3e-4) << i;
    EXPECT_NEAR(std::sqrt(diag(r.terms[kHaloKappa], r.n, i)) / hk[i], 1.0, 3e-4) << i;
    EXPECT_EQ(diag(r.terms[kCrossSquared], r.n, i), 0.0);
    // < 0.1% from the paper formula (docs/design/lensing.md §7.4).
    EXPECT_NEAR(s[i] / paper_result().sigma()[i], 1.0, 1e-3);
  }
}

TEST(CovarianceReference, CountsFromCoreHalo) {
  CovarianceConfig c;  // N_cl and b̄ from core/halo for [120, 200]
  const CovarianceResult r = gaussian_covariance(c);
  EXPECT_TRUE(r.counts_from_halo);
  EXPECT_NEAR(r.n_clusters / reference()["N_clusters"].get<double>(), 1.0, 1e-3);
  EXPECT_NEAR(r.mean_bias / reference()["mean_bias"].get<double>(), 1.0, 1e-3);
  const auto ref = ref_vector(reference()["sigma_total_paper_formula"]);
  const auto s = r.sigma();
  for (std::size_t i = 0; i < r.n; ++i) EXPECT_NEAR(s[i] / ref[i], 1.0, 1e-3) << i;
}

}  // namespace
}  // namespace anacal::cov
