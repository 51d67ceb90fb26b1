#pragma once
// The Gaussian covariance of the tangential shear profile, the paper's formula (docs/design/lensing.md §7.1,
// Jeong, Komatsu & Jain 2009 eq. 18, as Wu et al. 2019 use it):
//
//   Cov_ij = 1/(4π f_sky) ∫ ℓ dℓ/(2π) Ĵ2(ℓ; i) Ĵ2(ℓ; j)
//            × [(C_ℓ^hh + 1/n_h)(C_ℓ^κκ + σ_γ²/n_s) + (C_ℓ^hκ)²]
//
// with Ĵ2 the area average of J2(ℓθ) over annulus i. The expansion gives five terms; the
// shot × shape one is exact, σ_γ²/(N_cl n_s A_i) δ_ij (∫ ℓdℓ/2π Ĵ2,i Ĵ2,j = δ_ij/A_i), the other
// four are integrated over ℓ: log panels up to π/θ_max, then panels half an oscillation (π/θ_max)
// wide up to ell_max_factor/θ_min.
//
// N_cl and b̄ come from core/halo's counts for the richness bin (Tinker08 + Tinker10, the
// mass–richness relation, colossus planck18) unless given. The LSS spectra use the covariance
// reference's cosmology (halo::HaloCosmologyParams::covariance_lss()).
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/halo/cluster_counts.h"
#include "anacal/halo/linear_power.h"

namespace anacal::cov {

// paper: the formula above with C_κκ from z = 0. codelike: the public code's choices (no
// (C_hκ)² term, C_κκ from z = 0.1); the true survey area either way.
enum class Variant { kPaper, kCodelike };
Variant parse_variant(std::string_view name);  // "paper" | "codelike"; kInvalidArgument otherwise
std::string_view to_string(Variant variant);

// Area average of J2(ℓθ) over θ_lo <= θ < θ_hi (radians):
// 2π/(ℓ² A) [F(ℓθ_hi) − F(ℓθ_lo)], F(x) = ∫₀^x t J2(t) dt = 2 − 2J0(x) − x J1(x) (series for
// small x, where the closed form cancels).
double bin_averaged_j2(double ell, double theta_lo_rad, double theta_hi_rad);
double integral_t_j2(double x);  // F(x)

struct CovarianceConfig {
  double lambda_lo = 120, lambda_hi = 200;  // richness bin
  std::vector<double> edges_arcsec;         // empty = the paper's 15 linear bins, 15″…495″
  double z_source = 1.0;
  double z_halo_min = 0.2, z_halo_max = 0.4;
  Variant variant = Variant::kPaper;
  double area_deg2 = 18000;
  double n_source_arcmin2 = 27;
  double sigma_gamma = 0.3;  // per component
  // Both or neither: given, they replace the counts of core/halo.
  std::optional<double> n_clusters, mean_bias;
  halo::ClusterCountsSetup counts = halo::ClusterCountsSetup::paper();  // its lambda_edges are ignored
  halo::HaloCosmologyParams counts_cosmology = halo::HaloCosmologyParams::colossus_planck18();
  halo::HaloCosmologyParams lss_cosmology = halo::HaloCosmologyParams::covariance_lss();
  // Numerics: ℓ from ell_min to ell_max_factor/θ_min, 12 nodes per panel.
  double ell_min = 1.0;
  double ell_max_factor = 40.0;
  int log_panels_per_decade = 8;
  int threads = 0;  // 0 = all available CPUs

  void validate() const;  // kInvalidArgument naming the field
};

enum Term : std::size_t { kShotShape = 0, kHaloShape, kShotKappa, kHaloKappa, kCrossSquared, kNumTerms };
std::string_view term_name(Term t);  // "shot_x_shape", "Chh_x_shape", "shot_x_Ckk", "Chh_x_Ckk", "Chk_sq"

struct CovarianceResult {
  CovarianceConfig config;          // as used (edges filled in, N_cl and b̄ set)
  std::vector<double> edges_arcsec;
  double n_clusters = 0, mean_bias = 0;
  bool counts_from_halo = true;
  double f_sky = 0, n_h_per_sr = 0, n_s_per_sr = 0;
  double z_kappa_min = 0;
  std::size_t n = 0;
  std::array<std::vector<double>, kNumTerms> terms;  // row-major n×n each
  std::vector<double> total;                          // their sum (codelike: without kCrossSquared)
  double operator()(std::size_t i, std::size_t j) const { return total[i * n + j]; }
  std::vector<double> sigma() const;  // √diag(total)
};

CovarianceResult gaussian_covariance(const CovarianceConfig& config);

// N_cl and b̄ for one richness bin [lo, hi) from core/halo (the setup's other fields as given).
halo::RichnessBinCounts richness_bin_counts(const halo::HaloCosmology& cosmology, halo::ClusterCountsSetup setup,
                                            double lambda_lo, double lambda_hi);

// The paper's radial bins in arcsec: 15 linear bins, 15″ to 495″.
std::vector<double> paper_edges_arcsec();

}  // namespace anacal::cov
