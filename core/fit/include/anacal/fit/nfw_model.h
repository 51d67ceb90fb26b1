#pragma once
// The forward model of a binned tangential-shear profile (docs/design/lensing.md §8.1) behind a small
// interface, so that the fit does not care whether the bins are area averages or response-weighted
// galaxy sums (core/analysis).
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "anacal/cosmology/constants.h"
#include "anacal/cosmology/cosmology.h"
#include "anacal/lensing/nfw.h"

namespace anacal::fit {

// ⟨g_T^model⟩ per bin for a halo (log10 M200c [Msun], c200c). predict() is const and called
// concurrently by the sampler's threads, so implementations must be thread-safe.
class BinnedModel {
 public:
  virtual ~BinnedModel() = default;
  virtual std::size_t bins() const = 0;
  // out.size() == bins(). Non-finite values mark a halo the model cannot describe.
  virtual void predict(double log10_mass, double concentration, std::span<double> out) const = 0;
};

// (M200c, c) -> the angular NFW lens for one lens-source pair, with the distances, Σ_crit and
// ρ_crit(z_l) computed once (lensing::NfwHalo recomputes them for every halo). Agrees with
// NfwHalo to rounding (tested).
class NfwScaling {
 public:
  NfwScaling(double z_lens, double z_source, const cosmology::Cosmology& cosmology = cosmology::Cosmology::planck18(),
             cosmology::ConstantSet constants = cosmology::ConstantSet::kLenstronomy);
  // kInvalidArgument for M or c not finite and > 0 (from NfwLens).
  lensing::NfwLens lens(double m200c_msun, double concentration) const;
  double z_lens() const { return z_lens_; }
  double z_source() const { return z_source_; }
  double d_l_mpc() const { return d_l_mpc_; }
  double arcsec_per_mpc() const { return 1.0 / (d_l_mpc_ * arcsec_rad_); }  // physical Mpc at z_l
  cosmology::ConstantSet constants() const { return constants_; }

 private:
  double z_lens_, z_source_;
  cosmology::ConstantSet constants_;
  double rho_crit_ = 0, d_l_mpc_ = 0, sigma_crit_ = 0, arcsec_rad_ = 0;
};

// The area-weighted average of g_T over each annulus, ∫ θ g_T dθ / ∫ θ dθ (the model when no galaxy
// list is given), by a composite Gauss–Legendre rule on core/analysis' area-average nodes: each bin
// is cut into geometric panels with half-width <= 0.25 × centre (the integrand's nearest
// singularities, θ = 0 and the critical curve κ = 1, lie inside θ_lo), 8 points each. For the paper's bins this is 144 points and < 1e-10
// relative up to 1e15 Msun, < 1e-8 at 3e15 (tested against 32 points per bin). g_T comes from an
// interpolated table of the NFW functions in ln x (src/nfw_shear_table.h, ~1e-14 relative).
class AreaAverageNfwModel final : public BinnedModel {
 public:
  // kInvalidArgument unless 0 <= lo < hi for every bin and the lists have equal length, or for
  // points_per_panel outside 1..32 (core/analysis' grid).
  AreaAverageNfwModel(NfwScaling scaling, std::vector<double> theta_lo, std::vector<double> theta_hi,
                      int points_per_panel = 8, double max_half_width_ratio = 0.25);
  std::size_t bins() const override { return lo_.size(); }
  void predict(double log10_mass, double concentration, std::span<double> out) const override;

 private:
  NfwScaling scaling_;
  std::vector<double> lo_, hi_;
  std::vector<double> log_theta_, weight_;  // ln of the nodes, weights θ w / ∫ θ dθ of their bin
  std::vector<std::size_t> start_;           // bin b owns nodes [start_[b], start_[b + 1])
};

// A response-weighted forward model from the source galaxies themselves: bin b is
// Σ_i R_i g_T(θ_i) / Σ_i R_i over the galaxies with θ_lo <= θ_i < θ_hi (docs/design/lensing.md §8.1, exact).
class GalaxyWeightedNfwModel final : public BinnedModel {
 public:
  // kInvalidArgument for unequal lengths, a bin without galaxies or with Σ R <= 0.
  GalaxyWeightedNfwModel(NfwScaling scaling, std::vector<double> theta_lo, std::vector<double> theta_hi,
                         std::span<const double> galaxy_theta, std::span<const double> galaxy_response);
  std::size_t bins() const override { return start_.size() - 1; }
  void predict(double log10_mass, double concentration, std::span<double> out) const override;

 private:
  NfwScaling scaling_;
  std::vector<double> log_theta_, weight_;  // ln θ of the galaxies sorted by bin, weights R_i / Σ_b R
  std::vector<std::size_t> start_;      // bin b owns [start_[b], start_[b + 1])
};

// c(M200c [Msun]) for the "relation" concentration mode, with the name written into summaries
// (halo_concentration_relation in integration.h gives core/halo's relations).
struct ConcentrationRelation {
  std::string name;
  std::function<double(double m200c_msun)> c_of_m;
};

}  // namespace anacal::fit
