#pragma once
// The cluster test of the seed paper (issue 7 item 3; docs/design/lensing.md §3, §8; docs/design/simulation.md §3): for
// each halo (M200c, c200c) and realisation, a field and its 90-degree twin are simulated, measured
// in memory, and reduced to small exact sums about the halo centre: the profile sums of each twin
// (analysis::ProfileSums), and response sums binned in radius and in the true kappa at the detected
// position. A realisation is a pure function of (configuration fingerprint, halo, realisation,
// lens mode) and is stored as one small JSON file, so an interrupted run resumes, shards run on
// separate machines, and their files merge. The analysis reads the files back:
//   * stacked g_T per bin with the per-bin response and with the global response;
//   * shear bias m_b = g_T/g_true - 1 per bin against g_true (the NFW model over the detected
//     positions) and the fit m = a + b g^2;
//   * NFW fits (c fixed at the Table value, c free) per realisation and of the stack, for every
//     inner scale cut, with the per-bin and the global response;
//   * mean response against radius and against kappa, for the exact and the no-kappa modes.
// Covariance of the fits: the diagonal of the realisations' scatter (delete-one jackknife over
// realisations), because the fields' noise is not the analytic survey covariance's (the twins
// cancel most shape noise and the source density differs); see docs/architecture.md.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/analysis/exact_sum.h"
#include "anacal/analysis/profile_sums.h"
#include "anacal/config/settings.h"
#include "anacal/lensing/paper_table.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/noise.h"

namespace anacal::validation {

// The shear response as a smooth function of radius, R(θ) = a + b ln θ, fitted by least squares
// to per-bin mean responses with the source counts as weights. Per-bin responses carry their own
// pixel-noise scatter; the smooth model keeps the radial trend (R grows with κ towards the centre)
// without that scatter, where one global response would flatten the trend. `usable` needs two
// bins with sources at distinct radii.
struct SmoothResponse {
  double a = 0, b = 0;
  bool usable = false;
  double at(double theta) const;
};
SmoothResponse fit_smooth_response(const std::vector<double>& theta_mean, const std::vector<double>& mean_response,
                                   const std::vector<double>& counts);


enum class ClusterLensMode { kExact = 0, kNoKappa = 1 };

// How the images of a realisation pair up (issue 13 §2):
//   scene: the field and its 90-degree twin about the halo (the paper's design; the twin keeps
//     every source's intrinsic e_T, so shape noise does not cancel);
//   noise-cancelling: 4 images, the shape twins (each galaxy's intrinsic shape turned by 90 degrees
//     in place) lensed with (kappa, +gamma) and with (kappa, -gamma) at the same image positions,
//     the same image noise and renoising noise for the two signs. The odd part of g_T,
//     (g_T(+) - g_T(-))/2, is the multiplicative response with shape and pixel noise cancelled; the
//     even part (g_T(+) + g_T(-))/2 any additive tangential bias.
enum class ClusterDesign { kScene = 0, kNoiseCancelling = 1 };
std::string_view to_string(ClusterDesign design);                    // "scene", "noise-cancelling"
ClusterDesign cluster_design_from_string(std::string_view name);     // kInvalidArgument otherwise
std::string_view to_string(ClusterLensMode mode);                    // "exact", "no-kappa"
ClusterLensMode cluster_lens_mode_from_string(std::string_view name);  // kInvalidArgument otherwise

struct ClusterValidationConfig {
  std::vector<lensing::TableHalo> haloes{lensing::kPaperTable.begin(), lensing::kPaperTable.end()};
  int realisations = 4;
  std::vector<ClusterLensMode> modes = {ClusterLensMode::kExact};
  ClusterDesign design = ClusterDesign::kScene;
  std::uint64_t seed = 0;

  // The field (docs/design/simulation.md §1): CatSim stand-in at its density, LSST i band.
  std::int64_t size = 5000;
  double pixel_scale = 0.2;
  double psf_fwhm = 0.8, psf_beta = 2.5;
  double density_arcmin2 = 238.3;
  double noise_sigma = sim::kLsstIBandNoiseSigma;  // 0 = noiseless
  bool renoise = true;                             // AnaCal's noise-bias correction (seeded noise)
  double noiseless_threshold_variance = sim::kLsstIBandNoiseSigma * sim::kLsstIBandNoiseSigma;
  config::FpfsSettings fpfs;
  double z_lens = 0.25, z_source = 1.0;
  // Opt-in speed (issue 16): FFT sizes of the rendering and the generator of every normal deviate
  // (image noise and the renoising noise). In the fingerprint only when not the default, so the
  // results stored with the defaults keep theirs.
  render::FftRule render_fft = render::FftRule::kGalSim;
  sim::NoiseGenerator noise_generator = sim::NoiseGenerator::kPolar;

  // Binning of the stored sums (arcsec; the paper's 15 linear bins by default) and of kappa.
  std::vector<double> bin_edges_arcsec = {15, 47, 79, 111, 143, 175, 207, 239, 271, 303, 335, 367, 399, 431, 463, 495};
  std::vector<double> kappa_edges = {0, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0};

  // Inner scale cuts made per galaxy (physical Mpc at z_lens, as the paper "excluded source
  // galaxies" inside R_min): each is an extra edge of the stored profile sums, so a fit cut there
  // keeps, in the bin the cut falls in, exactly the galaxies at R >= R_min (and that bin's model is
  // averaged over the same galaxies). Cuts at a bin edge need no entry.
  std::vector<double> cut_radii_mpc = {0.1, 0.18, 0.2, 0.3, 0.4};

  // Analysis only (not part of the fingerprint). Each rmin must be one of cut_radii_mpc, a bin
  // edge, or at most the first edge.
  std::vector<double> rmin_mpc = {0.1, 0.18, 0.2, 0.3, 0.4};
  double reference_rmin_mpc = 0.2;  // the cut of the headline numbers
  int mcmc_steps = 0;               // > 0: the stack fits also run the sampler (burn-in half)
  std::uint64_t fit_seed = 1;
  int bootstrap_resamples = 100;    // of the realisations, per mass: the weights across masses
};

// kInvalidArgument naming the field.
void validate_config(const ClusterValidationConfig& config);
// SHA-256 (hex) of everything that changes a realisation's result.
std::string cluster_fingerprint(const ClusterValidationConfig& config);
// The edges (arcsec) of the stored profile sums: bin_edges_arcsec with every cut radius inside
// them added (sorted, duplicates within 1e-9 relative merged).
std::vector<double> stored_profile_edges(const ClusterValidationConfig& config);
// Images per realisation: 2 (scene) or 4 (noise-cancelling).
int cluster_member_count(const ClusterValidationConfig& config);
// The galaxy seed of (halo mass, realisation): the Table index of the mass when it is in the Table
// (else a hash of its bits), so the same mass gets the same fields in any list of masses; both lens
// modes share it (paired comparison).
std::uint64_t realisation_seed(std::uint64_t seed, double mass, int realisation);

// Count, Σ R and Σ R² per bin of some variable (radius or kappa), R = (R11 + R22)/2 per source.
struct ResponseHistogram {
  std::vector<double> edges;
  std::vector<std::int64_t> count;
  std::vector<analysis::ExactSum> sum_r, sum_r2;
  explicit ResponseHistogram(std::vector<double> edges = {});
  void add(double x, double r);  // ignored outside [edges.front(), edges.back())
  ResponseHistogram& operator+=(const ResponseHistogram& o);  // kInvalidArgument for other edges
  friend bool operator==(const ResponseHistogram&, const ResponseHistogram&) = default;
};

struct ClusterMemberSums {
  analysis::ProfileSums profile;
  ResponseHistogram by_radius, by_kappa;
  std::int64_t detections = 0, sources = 0;
  friend bool operator==(const ClusterMemberSums& a, const ClusterMemberSums& b) {
    return a.profile == b.profile && a.by_radius == b.by_radius && a.by_kappa == b.by_kappa &&
           a.detections == b.detections && a.sources == b.sources;
  }
};

struct ClusterUnit {
  int halo = 0;  // index into config.haloes
  int realisation = 0;
  ClusterLensMode mode = ClusterLensMode::kExact;
};

struct ClusterRealisationResult {
  std::string fingerprint;
  double mass = 0, concentration = 0;
  int realisation = 0;
  ClusterLensMode mode = ClusterLensMode::kExact;
  std::uint64_t seed = 0;
  // scene: rotation 0 and its 90-degree twin; noise-cancelling: shape twins 0, 1 with +gamma,
  // then 0, 1 with -gamma (cluster_member_count).
  std::vector<ClusterMemberSums> members;
  double simulate_seconds = 0, measure_seconds = 0;  // all images
  std::string host;
};

// Simulates and measures one unit (threads: 0 = the CPUs this process may use).
ClusterRealisationResult run_cluster_unit(const ClusterValidationConfig& config, const ClusterUnit& unit, int threads = 0,
                                          std::stop_token stop = {});

// Files: DIR/cluster_M<mass>_<mode>_r<realisation>.json, written atomically.
std::string cluster_result_file_name(double mass, ClusterLensMode mode, int realisation);
std::string format_cluster_result(const ClusterRealisationResult& result);
// kDataLoss naming `source` for anything malformed.
ClusterRealisationResult parse_cluster_result(std::string_view text, const ClusterValidationConfig& config,
                                              const std::string& source);
void write_cluster_result(const std::string& dir, const ClusterRealisationResult& result);
// nullopt if absent; kDataLoss if unreadable or malformed; kFailedPrecondition if it belongs to
// another configuration (fingerprint) or another unit.
std::optional<ClusterRealisationResult> read_cluster_result(const std::string& dir, const ClusterValidationConfig& config,
                                                            const ClusterUnit& unit);

// All units of the configuration, halo-major, then realisation, then mode; a shard i of n takes
// the (halo, realisation) pairs whose position in that order is i modulo n (both modes together).
std::vector<ClusterUnit> cluster_units(const ClusterValidationConfig& config, int shard_index = 0, int shard_count = 1);

struct ClusterRunOptions {
  std::string results_dir;  // created if missing
  int shard_index = 0, shard_count = 1;
  int threads = 0;
  std::stop_token stop{};
  // Called after each unit: (unit, computed (false = resumed from its file), result).
  std::function<void(const ClusterUnit&, bool, const ClusterRealisationResult&)> progress;
};

struct ClusterRunReport {
  int computed = 0, resumed = 0, replaced_corrupt = 0;
  double seconds = 0;
};

// Computes the shard's missing units (a corrupt file is recomputed and replaced).
ClusterRunReport run_cluster_validation(const ClusterValidationConfig& config, const ClusterRunOptions& options);

// Every unit of the configuration whose file exists (all shards), valid files only; a file of
// another configuration is kFailedPrecondition.
std::vector<ClusterRealisationResult> load_cluster_results(const ClusterValidationConfig& config, const std::string& dir);

// ---- Analysis ---------------------------------------------------------------------------------

struct ClusterProfileBin {
  double theta_lo = 0, theta_hi = 0, theta_mean = 0;
  std::int64_t n_sources = 0;
  double g_t = 0, g_t_err = 0, g_x = 0, g_x_err = 0;  // per-bin response, realisation scatter
  double g_t_global = 0;                              // ⟨e_T⟩_b / ⟨R_T⟩ of all bins
  double g_t_smooth = 0;                              // ⟨e_T⟩_b / R(θ) of the smooth response model
  double g_t_even = 0, g_t_even_err = 0;              // odd estimator: (g_T(+) + g_T(-))/2 (else NaN)
  double g_true = 0;                                  // Σ R_T g_true(θ_i) / Σ R_T (NFW truth of the mode)
  double m = 0, m_err = 0, m_global = 0, m_smooth = 0;  // g_t/g_true - 1
  double r_t = 0;                                     // Σ R_T / n
};

struct ResponseBin {
  double lo = 0, hi = 0;
  std::int64_t n = 0;
  double mean_r = 0, mean_r_err = 0;  // error: jackknife over realisations (>= 3), else within the sample
  double ratio_to_last = 0, ratio_to_last_err = 0;  // to the outermost (radius) / lowest-kappa populated bin
};

struct ResponseTrend {
  std::vector<ResponseBin> bins;
  double slope = 0, slope_err = 0, intercept = 0, chi2 = 0;  // weighted straight line R(x)
  int dof = 0;
};

struct MassFit {
  std::string response;  // "per-bin", "global" or "smooth"
  std::string concentration;  // "fixed" or "free"
  double rmin_mpc = 0;
  int bins_used = 0;
  double first_bin_lo_arcsec = 0;  // the inner edge of the first bin fitted (the cut, per galaxy)
  std::int64_t sources_used = 0;   // detections in the fitted bins of the stack
  // The stack.
  bool stack_usable = false;
  std::string stack_message;
  double stack_log10_mass = 0, stack_mass_bias = 0, stack_concentration = 0, stack_chi2 = 0;
  int stack_dof = 0;
  double stack_mass_bias_lo = 0, stack_mass_bias_hi = 0;  // 16/84 % with mcmc_steps > 0
  // Errors of the stack's bias over the realisations (>= 3, else NaN): delete-one jackknife of the
  // stack fit (the error), and the bootstrap's standard deviation (the weight across masses).
  double stack_mass_bias_err = 0, stack_mass_bias_boot_err = 0;
  std::vector<double> leave_one_out_bias;  // the jackknife's fits, in realisation order (complete or empty)
  // Per realisation: mean of M/M_true - 1, its scatter and the error of the mean.
  int realisations_fitted = 0;
  double mean_mass_bias = 0, mass_bias_scatter = 0, mean_mass_bias_err = 0;
  double mean_concentration = 0, concentration_scatter = 0;
  std::vector<double> realisation_mass_bias;
};

// A paired difference of two fit kinds on the same realisations (jackknife of the difference).
struct ResponseChoiceDifference {
  std::string concentration;
  double rmin_mpc = 0;
  double difference = 0, difference_err = 0;  // global- (or smooth-) response minus per-bin-response mass bias
};

struct ClusterHaloSummary {
  double mass = 0, concentration = 0;
  ClusterLensMode mode = ClusterLensMode::kExact;
  // "paper": the paper's estimator on the +gamma images; "odd": (g_T(+) - g_T(-))/2 over all four
  // images of the noise-cancelling design. headline: the estimator of the run's summary numbers
  // (odd when present).
  std::string estimator = "paper";
  bool headline = true;
  int realisations = 0;
  int images = 0, images_all = 0;  // images this estimator used; all images of the realisations
  std::vector<int> realisation_ids;
  std::int64_t detections = 0;
  std::string covariance;  // what the fits and errors used
  double global_r_t = 0;
  SmoothResponse smooth_response;  // of the stack: R(θ) = a + b ln θ
  std::vector<ClusterProfileBin> profile;
  double g_x_over_g_t = 0;          // Σ|g_x| / Σ|g_t| over bins (the twins' cancellation)
  double g_x_over_g_t_single = 0;   // the same from rotation 0 only
  double bias_a = 0, bias_a_err = 0, bias_b = 0, bias_b_err = 0, bias_chi2 = 0;  // m = a + b g^2
  int bias_points = 0;
  bool bias_usable = false;
  ResponseTrend response_radius, response_kappa;
  std::vector<MassFit> fits;  // exact mode only
  std::vector<ResponseChoiceDifference> global_minus_per_bin;  // exact mode, per (c, cut)
  std::vector<ResponseChoiceDifference> smooth_minus_per_bin;  // the same for the smooth response
  // Exact mode, paired with the no-kappa run of the same realisations (same galaxies): the
  // innermost-to-outermost response ratio of exact minus that of no-kappa (NaN without a pair).
  double response_ratio_minus_no_kappa = 0, response_ratio_minus_no_kappa_err = 0;
  int response_pairs = 0;
  // The innermost-to-outermost response ratio from the pooled R(kappa) line of this mode, at the
  // area-weighted NFW kappa of the two annuli (NaN without a usable line).
  double response_ratio_model = 0, response_ratio_model_err = 0, kappa_inner = 0, kappa_outer = 0;
  double simulate_seconds = 0, measure_seconds = 0;
};

// One fit kind (response, concentration, inner cut) over the masses of the run: the paper's "mean
// mass bias 0.24 +- 0.26 % ... scatter 0.8 %" reads as the mean over its 9 masses of each mass's
// bias, that mean's error (scatter / sqrt(9) = 0.27 %), and the scatter between the masses.
struct AcrossMasses {
  std::string estimator = "paper";  // "paper" or "odd"
  std::string response, concentration;
  double rmin_mpc = 0;
  int masses = 0;                        // with a usable stack fit
  double mean_bias = 0, bias_scatter = 0, mean_bias_err = 0;  // of the stack fits' M/M_true - 1
  // The paper's mean: each mass weighted by 1/σ_boot² (its bootstrap variance), error 1/√Σw;
  // NaN unless every used mass has a bootstrap error.
  double weighted_mean_bias = 0, weighted_mean_bias_err = 0;
  double mean_of_realisations = 0;       // the same mean over the per-realisation means
};

// The mean response as one straight line in kappa pooled over haloes, R(kappa) = a + s kappa:
// every halo's response-vs-kappa histogram (kappa of the exact NFW model at each detection) summed,
// the line fitted to the bin means at the bin centres with fixed weights n_b / var_b of the total.
// Per-bin responses are noisy (the per-detection response scatters ~4x its mean), but the kappa
// dependence is one law for every mass: pooling the haloes measures it where no single radial bin
// of one halo can. Errors: delete-one jackknife over the units; a unit is one realisation index
// with that realisation of every halo (independent fields: each (mass, realisation) has its own seed).
struct PooledResponseModel {
  bool usable = false;    // a line through >= 2 populated bins
  int haloes = 0, units = 0;
  double intercept = 0, intercept_err = 0, slope = 0, slope_err = 0, chi2 = 0;
  int dof = 0;
  std::vector<double> loo_intercept, loo_slope;  // the leave-one-unit-out lines (>= 3 units, else empty)
  double at(double kappa) const { return intercept + slope * kappa; }
  // R(kappa_inner) / R(kappa_outer) and its jackknife error (NaN without >= 3 units).
  double ratio(double kappa_inner, double kappa_outer) const;
  double ratio_err(double kappa_inner, double kappa_outer) const;
};
// per_halo[h]: realisation id -> that realisation's histogram (all with the same edges).
PooledResponseModel fit_pooled_response(const std::vector<std::map<int, ResponseHistogram>>& per_halo);

struct ClusterValidationSummary {
  std::string fingerprint;
  std::vector<ClusterHaloSummary> haloes;  // config order, modes inside; absent ones skipped
  std::vector<AcrossMasses> across_masses;  // one per fit kind, exact mode
  // Inverse-variance means over the haloes of each mode (index: 0 exact, 1 no-kappa) of the
  // innermost-to-outermost response ratio and of dR/dkappa (NaN when no halo has an error).
  double response_ratio_mean[2] = {0, 0}, response_ratio_err[2] = {0, 0};
  double dr_dkappa_mean[2] = {0, 0}, dr_dkappa_err[2] = {0, 0};
  int response_haloes[2] = {0, 0};
  PooledResponseModel response_model[2];  // the headline estimator's haloes of each mode
  // m = a + b g^2 over every exact-mode bin of every halo.
  double bias_a = 0, bias_a_err = 0, bias_b = 0, bias_b_err = 0, bias_chi2 = 0;
  int bias_points = 0;
  bool bias_usable = false;
  int realisations_used = 0;                   // result files used
  int images_used = 0;                         // their images (2 or 4 each)
  double simulate_seconds = 0, measure_seconds = 0;  // summed over the files
  double seconds_per_image = 0;
  double analysis_seconds = 0;
};

// AcrossMasses for every fit kind of the exact-mode haloes (the first one's list of kinds).
std::vector<AcrossMasses> across_masses(const std::vector<ClusterHaloSummary>& haloes);

ClusterValidationSummary summarise_cluster_validation(const ClusterValidationConfig& config,
                                                      const std::vector<ClusterRealisationResult>& results);
std::string cluster_summary_json(const ClusterValidationSummary& summary, const ClusterValidationConfig& config,
                                 const ClusterRunReport* run = nullptr);
std::string cluster_summary_text(const ClusterValidationSummary& summary, const ClusterRunReport* run = nullptr);

}  // namespace anacal::validation
