#pragma once
// The NFW mass fit of a binned tangential-shear profile (docs/design/lensing.md §8.2): ln L = −χ²/2 with the
// full covariance (Cholesky) or per-bin σ, flat priors in (log10 M200c, c200c), the concentration
// free, fixed or tied to c(M), scale cuts, a maximum-posterior optimiser and the ensemble sampler.
// The result is a FitSummary with usable/converged flags, never a bare number.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "anacal/fit/ensemble_sampler.h"
#include "anacal/fit/nfw_model.h"

namespace anacal::fit {

// A measured profile: bins [theta_lo, theta_hi) in arcsec, ⟨g_T⟩ per bin, and either per-bin σ
// or a full covariance (N × N, row-major). When both are given the covariance is used.
struct ProfileData {
  std::vector<double> theta_lo, theta_hi, g_t;
  std::vector<double> sigma;
  std::vector<double> covariance;
  std::string source = "profile";  // names the data in error messages (e.g. the file path)
};

// kInvalidArgument naming `source` for: no bins, unequal column lengths, non-finite values,
// theta_lo >= theta_hi, σ <= 0, neither σ nor covariance; and for the covariance: wrong size,
// non-finite, not symmetric (relative 1e-8), not positive-definite.
void validate_profile(const ProfileData& data);
// The covariance part of that: N × N, finite, symmetric (relative 1e-8), positive-definite.
void validate_covariance(const std::vector<double>& covariance, const std::string& source);

enum class ConcentrationMode { kFree, kFixed, kRelation };

struct ProfileFitOptions {
  ConcentrationMode mode = ConcentrationMode::kFree;
  double fixed_concentration = 4.0;  // kFixed
  std::optional<ConcentrationRelation> relation;  // required for kRelation
  // Flat priors (open intervals).
  double log10_mass_min = 13.0, log10_mass_max = 16.0;
  double concentration_min = 1.0, concentration_max = 15.0;
  // Scale cut: only bins with θ_lo >= the cut are used (rows and columns of the covariance too;
  // core/analysis's rule, 1e-12 relative slack: 0.2 Mpc = 49.5″ at z = 0.25 keeps the paper's bins
  // from [79, 111) on). At most one of these may be > 0; Mpc is physical at z_lens.
  double rmin_arcsec = 0.0, rmin_mpc = 0.0;
  double arcsec_per_mpc = 0.0;  // needed with rmin_mpc: NfwScaling::arcsec_per_mpc()
  SamplerOptions sampler;  // defaults: 32 walkers, 10000 steps, 5000 burn-in (the paper's)
  double initial_ball_width = 1e-3;  // in log10 M and in c
  bool run_sampler = true;           // false: the optimiser only (posterior fields stay empty)
  double converged_tau_factor = 50;  // converged: kept steps > factor × τ for every parameter
  double min_acceptance = 0.1, max_acceptance = 0.9;  // the "sane" range for usable
};

struct ParameterSummary {
  std::string name;
  bool free = true;  // false: fixed, or derived from c(M)
  double best_fit = 0;
  double median = 0, p16 = 0, p84 = 0;  // posterior percentiles (equal to best_fit when fixed)
  double mean = 0, stddev = 0;
};

struct FitSummary {
  bool usable = false;     // converged, acceptance in range, finite χ², best fit inside the prior
  bool converged = false;  // every kept chain longer than converged_tau_factor × τ
  std::string message;     // why not usable, or "ok"
  ConcentrationMode mode = ConcentrationMode::kFree;
  std::string concentration_model;  // "free", "fixed:<c>" or the relation's name
  ParameterSummary log10_mass, concentration;
  double correlation = 0;  // posterior correlation of (log10 M, c); 0 unless c is free
  double chi2 = 0;         // at the best fit
  int dof = 0;             // bins used − free parameters
  double chi2_per_dof = 0;
  std::vector<int> bins_used;  // indices into the profile
  double scale_cut_arcsec = 0;
  // Sampler diagnostics.
  std::vector<double> acceptance;  // per walker
  double mean_acceptance = 0;
  std::vector<double> autocorr_time;  // per free parameter, in steps
  double effective_samples = 0;       // walkers × kept steps / max τ (in kept-step units)
  std::size_t samples = 0;            // walkers × kept steps
  int walkers = 0, steps = 0, burn = 0, thin = 0, threads = 0;
  std::uint64_t seed = 0;
  int optimizer_evaluations = 0;
  bool optimizer_converged = false;
  double optimizer_seconds = 0, sampler_seconds = 0, total_seconds = 0;
  SamplerResult chain;  // the kept samples (log10 M[, c])

  std::string brief_report() const;
};

// Fits `model` (one prediction per profile bin) to `data`. kInvalidArgument for invalid data or
// options, a model with the wrong number of bins, or a scale cut leaving fewer bins than free
// parameters + 1, or kRelation without a relation.
FitSummary fit_profile(const ProfileData& data, const BinnedModel& model, const ProfileFitOptions& options);

// The options' scale cut in arcsec (rmin_arcsec, or rmin_mpc × arcsec_per_mpc); kInvalidArgument
// for both given, a negative cut, or a cut in Mpc without arcsec_per_mpc.
double scale_cut_arcsec(const ProfileFitOptions& options);

// Bins used by a scale cut (in arcsec) under the rule above.
std::vector<int> bins_after_scale_cut(const ProfileData& data, double rmin_arcsec);

std::string to_string(ConcentrationMode mode);

}  // namespace anacal::fit
