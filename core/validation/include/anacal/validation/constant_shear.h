#pragma once
// The constant-shear test of the FPFS estimator (docs/design/fpfs.md §9, §9.1; docs/design/simulation.md §3.4).
//
// Work is split into independent groups (the jackknife units, and the units a driver may shard):
// group k draws its own galaxies from the seed and measures, for every requested (population,
// |gamma|, kappa), a +g and a -g image that share the galaxies, the image noise and the renoising
// noise, with 4 rotations per galaxy (0/45/90/135 deg in shape angle) and centres uniformly random
// inside their pixel (never a common sub-pixel phase, §9.1). Two estimates per image pair: forced
// at the true centres (the response) and the estimator's own detection (the pipeline). Shear is on
// component 1; gamma is the shear, g_true = gamma/(1 - kappa), mu = 1/((1 - kappa)^2 - gamma^2).
//
//   isolated: a grid of cell_pixels cells (the 64-px FPFS stamps abut, never overlap); the 4
//             rotations of a galaxy sit in 4 cells; each galaxy is lensed about its own centre.
//   blended:  a random layout at the CatSim density; by default (BlendedPositions::kSheared, the
//             paper's blends) the whole scene is mapped by the lens, theta = sqrt(mu) S(g) beta
//             about the image centre (neighbours shear together, so a source moves between the +g
//             and -g images and the shared noise and its neighbours' light no longer sit at the
//             same place relative to it); kFixed keeps every source at the pair's mean position
//             sqrt(mu/(1 - g^2)) beta in both images and shears only the shapes. The source square
//             shrinks with the stretch so both images hold every source; one image per rotation,
//             each with its own noise.
//
// Group results are pure functions of (config fingerprint, group index, entry), independent of
// the thread count, and are stored one small file per group so that an interrupted run resumes.
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/config/settings.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/noise.h"
#include "anacal/sim/source_lensing.h"
#include "anacal/validation/bias_sums.h"

namespace anacal::validation {

enum class Population { kIsolated = 0, kBlended = 1 };
std::string_view to_string(Population population);  // "isolated", "blended"
Population population_from_string(std::string_view name);  // kInvalidArgument otherwise

// Where the blended sources sit in the +g and -g images (see the file comment).
//   kSheared: the lensed scene, theta = sqrt(mu) S(+-g) beta: tests the estimator on blends that
//             shear together (the paper's blends; neighbour positions respond to the shear too).
//   kFixed:   the same image positions in both images, only the shapes sheared: the shared noise
//             and the neighbours' light cancel in the +g/-g difference, so it tests the shape
//             response in crowded fields at a far smaller noise, not the blends' shear response.
enum class BlendedPositions { kSheared = 0, kFixed = 1 };
std::string_view to_string(BlendedPositions positions);  // "sheared", "fixed"
BlendedPositions blended_positions_from_string(std::string_view name);  // kInvalidArgument otherwise

struct ConstantShearConfig {
  std::vector<double> gammas = {0.02, 0.08, 0.14};  // |gamma| of component 1
  std::vector<double> kappas = {0.0, 0.05, 0.10};
  std::vector<Population> populations = {Population::kIsolated, Population::kBlended};
  int groups = 64;
  std::uint64_t seed = 0;

  // Observation: LSST-like (docs/design/simulation.md §1.1).
  double pixel_scale = 0.2;
  double psf_fwhm = 0.8, psf_beta = 2.5;  // Moffat, rendered and measured
  double noise_sigma = sim::kLsstIBandNoiseSigma;  // 0 = noiseless images
  bool renoise = true;  // AnaCal's noise-bias correction with an independent noise image (same sigma)
  // Variance the estimator's thresholds assume when noise_sigma = 0.
  double noiseless_threshold_variance = sim::kLsstIBandNoiseSigma * sim::kLsstIBandNoiseSigma;
  config::FpfsSettings fpfs;  // the estimator (default: the anacal071 preset)

  // Isolated population: cells x cells grid (even), cell_pixels apart, galaxies of the CatSim
  // stand-in in the whole 0.5-mag bins of its histogram starting in [isolated_mag_min,
  // isolated_mag_max): by default 22.5 <= i < 25.5, AnaCal's grid-test range from 22.5 (brighter
  // ones sit at the M00 < 500 cut, whose narrow window only adds noise) to about the LSST gold limit
  // 25.3 (fainter ones carry little weight at this noise and cost as much).
  int isolated_cells = 16;
  int cell_pixels = 64;
  double isolated_mag_min = 22.5;
  double isolated_mag_max = 25.5;
  double isolated_hlr_min = 0.05;  // arcsec: disk sizes below are clipped (the stand-in's own floor)
  // false: the CatSim stand-in above; true: AnaCal's grid-test galaxies (docs/design/fpfs.md §9.1): exponential
  // disks, hlr U[0.25, 0.6]", i U[isolated_mag_min, 25), axis ratio U(0.2, 1) like the stand-in's disks.
  bool isolated_anacal_grid = false;
  // Blended population: blended_size^2 images, blended_density sources/arcmin^2 in the source plane
  // (the full CatSim stand-in), sources kept >= margin_pixels inside the image after lensing.
  int blended_size = 1024;
  double blended_density = 238.3;
  int margin_pixels = 48;
  BlendedPositions blended_positions = BlendedPositions::kSheared;

  // Ablations of the estimator (docs/validation.md, "Constant-shear appendix").
  // unit_weight: every measured row counts with w = 1 and dw/dg = 0 (no selection weight; rows
  // flagged non-finite stay out), so m and b are those of the ellipticity e alone.
  bool unit_weight = false;
  // > 0: the estimator's thresholds (sigma0, sigma_v) assume this pixel noise sigma whatever
  // noise_sigma is, so a noise scan keeps one selection; 0: the image's noise (noiseless images:
  // noiseless_threshold_variance).
  double threshold_noise_sigma = 0;
  // Opt-in speed (issue 16), as for the cluster validation: in the fingerprint only when not the
  // default.
  render::FftRule render_fft = render::FftRule::kGalSim;
  sim::NoiseGenerator noise_generator = sim::NoiseGenerator::kPolar;
};

// kInvalidArgument naming the option: empty lists, |gamma| outside (0, 0.5), kappa outside [0, 0.5),
// duplicate values, groups < 1, odd or too few cells, bad sizes or densities.
void validate(const ConstantShearConfig& config);

// SHA-256 of everything a group's numbers depend on except the entry lists and the group count
// (so a run can be extended with more groups or entries and reuse what is stored). Options added
// later enter only when not at their default, so results stored before they existed still resume.
std::string fingerprint(const ConstantShearConfig& config);

struct EntryKey {
  Population population = Population::kIsolated;
  double gamma = 0, kappa = 0;
  double g_true() const { return gamma / (1 - kappa); }
  friend bool operator==(const EntryKey&, const EntryKey&) = default;
};
std::vector<EntryKey> entries_of(const ConstantShearConfig& config);  // population, kappa, gamma order

// The blended scene of one entry as the runner draws it: the indices of the sources kept inside
// both images and, per sign (0 = +g, 1 = -g), each kept source's lensing and image position
// (pixels, 0-based, in a blended_size^2 image). `bx`, `by`: source-plane positions in pixels from
// the image centre.
struct BlendedPlacement {
  std::vector<std::size_t> kept;
  std::vector<sim::SourceLensing> lensed[2];
  std::vector<double> x[2], y[2];
};
BlendedPlacement place_blended(const ConstantShearConfig& config, const EntryKey& entry, std::span<const double> bx,
                               std::span<const double> by);

struct EntrySums {
  EntryKey key;
  std::int64_t galaxies = 0;  // galaxy images per sign (rotated copies counted)
  PairSums forced, detect;
  friend bool operator==(const EntrySums&, const EntrySums&) = default;
};

struct GroupResult {
  int group = 0;
  std::string fingerprint;
  std::vector<EntrySums> entries;
  double seconds = 0;  // compute time (not part of equality)
  const EntrySums* find(const EntryKey& key) const;
};

// Shared, read-only state of a run (renderer, estimator), built once from the config.
class GroupRunner {
 public:
  explicit GroupRunner(const ConstantShearConfig& config);  // validates
  ~GroupRunner();
  GroupRunner(const GroupRunner&) = delete;
  GroupRunner& operator=(const GroupRunner&) = delete;

  const ConstantShearConfig& config() const;
  const std::string& fingerprint() const;
  // Simulates and measures `entries` of group `group` on the calling thread (plus `threads` - 1
  // helpers inside the estimator and renderer; results do not depend on it).
  GroupResult run(int group, const std::vector<EntryKey>& entries, int threads = 1,
                  const std::stop_token& stop = {}) const;

 private:
  struct Impl;
  Impl* impl_;
};

// Results files: <dir>/group-NNNNNN.txt, written atomically (temp name + rename); doubles and
// exact sums in hex, so that a stored group reads back bit for bit.
std::string group_file_name(int group);
std::string format_group(const GroupResult& result);
GroupResult parse_group(std::string_view text, const std::string& source);  // kDataLoss naming source
void write_group_file(const std::string& dir, const GroupResult& result);
std::optional<GroupResult> read_group_file(const std::string& dir, int group);  // nullopt if absent

struct EntryResult {
  EntryKey key;
  double g_true = 0;
  std::int64_t galaxies = 0;  // per sign over all groups
  BiasEstimate forced, detect;
};

// m = a + b g_true^2 (core/fit's weighted least squares, weights 1/σ_m² of the entries), with
// errors from the delete-one-group jackknife of the fit itself (the entries share galaxies and
// noise, so the fit's formal errors, also given, are too small).
struct BiasFit {
  Population population = Population::kIsolated;
  bool detect = false;               // false: forced estimate
  std::optional<double> kappa;       // nullopt: all kappas together (g_true = gamma/(1 - kappa))
  int points = 0;
  double a = 0, a_err = 0, b = 0, b_err = 0;
  double a_err_formal = 0, b_err_formal = 0, chi2 = 0;
};

struct ConstantShearSummary {
  std::string fingerprint;
  int groups = 0, groups_computed = 0, groups_resumed = 0;
  double seconds = 0;         // wall time of this run
  double group_seconds = 0;   // compute time summed over the groups computed now
  std::vector<EntryResult> entries;  // entries_of(config) order
  std::vector<BiasFit> fits;         // when more than one gamma
};

// Merges group results (any order; each group once) into estimates and fits. kInvalidArgument if
// a group lacks an entry or the fingerprints differ; needs >= 2 groups.
ConstantShearSummary summarise(const ConstantShearConfig& config, std::span<const GroupResult> groups);

struct RunOptions {
  int threads = 0;            // 0 = available CPUs; groups run in parallel, one per thread
  std::string results_dir;    // empty: keep nothing; else store/resume per-group files here
  std::stop_token stop{};
  // Called (serialised) after each group finishes or is loaded: (done, total, loaded from disk).
  std::function<void(int, int, bool)> progress;
};

// Runs (or resumes) groups 0 .. config.groups - 1 and summarises them. A stored group with another
// fingerprint is kFailedPrecondition naming the file; one missing entries is completed and rewritten.
ConstantShearSummary run_constant_shear(const ConstantShearConfig& config, const RunOptions& options = {});

}  // namespace anacal::validation
