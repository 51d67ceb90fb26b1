#pragma once
// The mass–richness relation and expected cluster counts per richness bin (docs/design/lensing.md §6), as
// the covariance needs them (N_cl and the mean Tinker10 bias b̄ of each bin).
//
//   ⟨ln λ | M⟩ = ln A + B ln(M200c / 3e14 Msun/h), ln λ | M ~ N(⟨ln λ⟩, σ_lnλ)
//   N(bin) = Σ_shells V_shell ∫ dlnM (dn/dlnM)_Tinker08,200c(z_shell) P(bin | M)
//   b̄ = [same with b_Tinker10(M, z_shell)] / N,   M̄ likewise with M
// with P(bin | M) = Φ((ln λ_hi − μ)/σ) − Φ((ln λ_lo − μ)/σ). Each shell is evaluated at its
// central redshift (one shell: z 0.2–0.85 at z = 0.525, the public notebook's procedure). The mass
// integral is the trapezoid rule in ln M on the notebook's grid (600 log points, 1e12–1e16
// Msun/h). Masses in Msun/h, colossus planck18 (the relation was used with colossus' units).
#include <vector>

#include "anacal/halo/linear_power.h"

namespace anacal::halo {

struct MassRichnessRelation {
  double ln_a = 3.74;
  double b = 1.22;
  double sigma_ln_lambda = 0.18;
  double pivot_msun_h = 3e14;

  double mean_ln_lambda(double m_msun_h) const;  // kInvalidArgument for M <= 0
  // exp⟨ln λ | M⟩: the Table's "mean λ" (no σ²/2 term).
  double mean_lambda(double m_msun_h) const;
  double bin_probability(double m_msun_h, double lambda_lo, double lambda_hi) const;
};

struct ClusterCountsSetup {
  std::vector<double> lambda_edges = {10, 20, 45, 70, 120, 200, 300};  // the paper's text
  double z_min = 0.2, z_max = 0.85;
  int z_shells = 1;
  double area_deg2 = 18000;
  double log10_m_min = 12, log10_m_max = 16;  // Msun/h
  int mass_points = 600;
  MassRichnessRelation relation;

  // The default: the paper's bins, z 0.2–0.85, one shell (docs/design/lensing.md §6).
  static ClusterCountsSetup paper();
  // The public notebook's bins (10, 20, 30, 45, 70, 120, 220, 300), z 0.2–0.85, one shell.
  static ClusterCountsSetup public_notebook();
};

struct RichnessBinCounts {
  double lambda_lo = 0, lambda_hi = 0;
  double n_clusters = 0;
  double mean_m200c_msun_h = 0;
  double mean_bias = 0;  // Tinker10, 200c
};

// kInvalidArgument for unsorted or non-positive edges, z_min < 0 or z_max <= z_min, shells or mass
// points < 1 / 2, or a non-positive area.
std::vector<RichnessBinCounts> cluster_counts(const HaloCosmology& cosmology, const ClusterCountsSetup& setup);

// The bin of `setup.lambda_edges` holding λ (lo <= λ < hi), or -1 outside all bins.
int richness_bin_index(const std::vector<double>& lambda_edges, double lambda);

}  // namespace anacal::halo
