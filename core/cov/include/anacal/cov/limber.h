#pragma once
// Limber angular power spectra for the g_T covariance (docs/design/lensing.md §7.1): C_ℓ^κκ of a single source
// plane, and C_ℓ^hh, C_ℓ^hκ of halos spread uniformly in comoving volume over a redshift slab
// with linear bias b̄ (2-halo term). Flat sky, k = (ℓ + ½)/χ, linear P(k, z) from
// halo::HaloCosmology (EH98, σ8-normalised, growth D(z)); distances in Mpc/h.
//
//   W_κ(χ) = (3/2) Ω_m (H0/c)² (1 + z) χ (χ_s − χ)/χ_s
//   C^κκ = ∫_{χ(z_κ,min)}^{χ_s} dχ W_κ²/χ² P,   n(χ) = χ²/V over the slab, V = ∫ χ² dχ
//   C^hh = b̄² ∫ dχ n²/χ² P,                   C^hκ = b̄ ∫ dχ n W_κ/χ² P
//
// The χ integrals use composite Gauss–Legendre panels in z with χ, dχ/dz and D(z) tabulated once;
// the spectra are evaluated directly (exact) or from a table in ln ℓ (cubic Lagrange in ln C,
// < 1e-5 relative), which the covariance uses.
#include <vector>

#include "anacal/halo/linear_power.h"

namespace anacal::cov {

struct LimberSetup {
  double z_source = 1.0;
  double z_kappa_min = 0.0;                  // lower end of the lensing kernel (clens: 0.1)
  double z_halo_min = 0.2, z_halo_max = 0.4; // the halo slab (the public code's 0.2–0.4)
  int kappa_panels = 40, halo_panels = 8;    // Gauss–Legendre panels in z (16 nodes each)
};

struct AngularSpectra {
  double kk = 0, hh = 0, hk = 0;
};

class LimberSpectra {
 public:
  // kInvalidArgument unless 0 <= z_kappa_min < z_source, 0 <= z_halo_min < z_halo_max <= z_source
  // and the panel counts are >= 1. The cosmology must outlive this object.
  LimberSpectra(const halo::HaloCosmology& cosmology, const LimberSetup& setup);

  const LimberSetup& setup() const { return setup_; }
  // Direct quadrature at ℓ > 0 (kInvalidArgument otherwise); hh and hk for b̄ = 1.
  AngularSpectra unit_bias(double ell) const;
  AngularSpectra at(double ell, double mean_bias) const;
  // The parts: C^κκ alone, or C^hh and C^hκ (b̄ = 1) alone (kk left 0).
  double kappa_kappa(double ell) const;
  AngularSpectra halo_unit_bias(double ell) const;

 private:
  struct Node {
    double chi, weight, growth2;  // weight includes dχ/dz and the kernel factors
  };
  double power(const Node& node, double ell_half) const;  // P((ℓ + ½)/χ, z) at a node

  const halo::HaloCosmology* cosmology_;
  LimberSetup setup_;
  std::vector<Node> kappa_, halo_hh_, halo_hk_;
};

// C_ℓ tabulated on log grids over [ell_min, ell_max] and interpolated; for ℓ outside the table,
// the exact integral. C^κκ (a broad kernel, smooth in ℓ) needs fewer points per decade than the
// thin halo slab's C^hh and C^hκ, which keep BAO wiggles.
class SpectraTable {
 public:
  SpectraTable(const LimberSpectra& spectra, double ell_min, double ell_max, int halo_points_per_decade = 100,
               int kappa_points_per_decade = 30, int threads = 0);
  AngularSpectra unit_bias(double ell) const;

 private:
  struct Grid {
    double ln_min = 0, step = 0;
    std::vector<double> a, b;  // ln of the tabulated spectra (b unused for κκ)
    // Lagrange stencil for ln ℓ; false outside the grid.
    bool stencil(double ln_ell, int& i0, double w[4]) const;
  };
  const LimberSpectra* spectra_;
  Grid kappa_, halo_;
};

}  // namespace anacal::cov
