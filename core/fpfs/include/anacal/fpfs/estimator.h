#pragma once
// The FPFS shear estimator, catalogue-identical to AnaCal 0.7.1's fpfs.process_image (docs/design/fpfs.md,
// fpfs-anacal-notes.md). Build an Estimator once per (settings, PSF, pixel scale, noise variance,
// zero point): that fixes k_lim, the kernels, the PSF deconvolution, the mode noise sigma0/sigma_v
// and every threshold. Then process() any number of images, concurrently if wished (process() is
// const and thread-safe).
//
//   fpfs::EstimatorOptions opt;
//   opt.fpfs = settings.fpfs;                       // anacal071 or paper_table1 preset
//   opt.psf = psf::prepare_psf_image(raw_psf).image;  // npix x npix, centre (npix/2, npix/2)
//   opt.pixel_scale = 0.2; opt.noise_variance = 0.3549; opt.mag_zero = 30;
//   fpfs::Estimator est(opt);                        // throws core::Error on bad input
//   fpfs::Result r = est.process(image, fpfs::Renoising::image(noise), nullptr, {.threads = 2});
//   io::Table t = fpfs::make_table(r.rows, r.extra);  // AnaCal's columns, then fpfs_flux, fpfs_snr
//
// Results are bit-identical for any thread count; rows come in AnaCal's order (patch row, patch
// column, then row and column inside the patch interior), or in the order of the forced positions.
#include <cstdint>
#include <optional>
#include <stop_token>

#include "anacal/core/progress.h"
#include <string>
#include <vector>

#include "anacal/config/settings.h"
#include "anacal/core/image.h"
#include "anacal/fpfs/catalogue.h"
#include "anacal/fpfs/detect.h"
#include "anacal/fpfs/kernels.h"
#include "anacal/fpfs/measure.h"
#include "anacal/fpfs/noise.h"
#include "anacal/fpfs/types.h"
#include "anacal/io/header.h"
#include "anacal/psf/psf_model.h"

namespace anacal::fpfs {

struct EstimatorOptions {
  config::FpfsSettings fpfs;  // threshold_units: absolute (x zero_point_ratio) or sigma (x sigma0/sigma_v)
  // Exactly npix x npix, centre on index (npix/2, npix/2), including the pixel response, normally
  // of unit sum (it is used as given, like AnaCal; psf::prepare_psf_image crops/pads and normalises).
  core::ImageD psf;
  double pixel_scale = 0;     // arcsec/pixel
  double noise_variance = 0;  // per-pixel variance V of the image noise (> 0 even for noiseless images)
  double mag_zero = 30.0;     // only rescales the absolute thresholds
  // Optional noise power spectrum on the npix x (npix/2 + 1) half plane (see noise.h): only its
  // shape is used, its k = 0 value is set to 2 V npix^2. Default: white noise.
  std::optional<HalfPlane> noise_power;
};

struct KernelSummary {
  double sigma_arcsec = 0;
  Kmax kmax;               // steps, raw crossing, kmax (rad/pixel), klim (rad/arcsec)
  int num_k_points = 0;    // k points where the kernels survive both cuts
};

struct EstimatorSummary {
  int npix = 0;
  double pixel_scale = 0;
  double noise_variance = 0;        // V
  double covariance_variance = 0;   // 2V: AnaCal's process_image doubles it, renoised or not
  double mag_zero = 30;
  double zero_point_ratio = 1;      // 10^((mag_zero - 30)/2.5), applied with absolute units
  bool white_noise = true;
  double psf_sum = 0;
  KernelSummary kernel;                      // sigma_shapelets
  std::vector<KernelSummary> extra_kernels;  // sigma_shapelets1, sigma_shapelets2 when > 0
  NoiseSigmas sigmas;                        // sigma0 (M00) and sigma_v, with 2V
  SelectionCuts cuts;                        // effective values used for the weights
  DetectionCuts detection;                   // effective values on the smoothed patches
  double setup_seconds = 0;
};

// The renoising (noise-bias correction) mode.
class Renoising {
 public:
  enum class Kind { kNone, kImage, kSeed };
  static Renoising none() { return Renoising(); }
  // A pure-noise image of the image's shape and noise level; not copied, must outlive process().
  static Renoising image(const core::ImageD& noise) {
    Renoising r;
    r.kind_ = Kind::kImage;
    r.image_ = &noise;
    return r;
  }
  // A noise image generated from `seed` with variance V (noise_image.h), held for the call (one
  // more image of memory); deterministic across machines and thread counts.
  // `masked` (optional, the image's shape, must outlive process()): pixels where it is nonzero are
  // set to 0 in the generated noise, as the caller set them in the image (anacal.mask semantics:
  // a masked pixel is zero in the image and in the renoising noise).
  static Renoising seed(std::uint64_t seed, const core::Image<std::uint8_t>* masked = nullptr) {
    Renoising r;
    r.kind_ = Kind::kSeed;
    r.seed_ = seed;
    r.masked_ = masked;
    return r;
  }
  Kind kind() const { return kind_; }
  const core::ImageD* noise_image() const { return image_; }
  std::uint64_t seed_value() const { return seed_; }
  const core::Image<std::uint8_t>* masked_pixels() const { return masked_; }

 private:
  Kind kind_ = Kind::kNone;
  const core::ImageD* image_ = nullptr;
  std::uint64_t seed_ = 0;
  const core::Image<std::uint8_t>* masked_ = nullptr;
};

std::string to_string(Renoising::Kind kind);  // "none", "image", "seed"

struct ProcessOptions {
  int threads = 0;            // 0 = core::available_cpus()
  std::stop_token stop{};     // checked between patches and between source batches
  bool keep_modes = false;    // also return the raw modes (x, and y when renoising)
  core::Progress* progress = nullptr;  // stages "noise generation", "detection", "measurement"
  // A PSF varying across the field (AnaCal's psf_object), used in measurement only: each source is
  // measured with psf_model->at(x, y) at its rounded pixel, its renoising noise with that PSF
  // rotated by 90 degrees; one deconvolution per distinct cell() (exact: the same PSF gives the
  // same bits). Detection, kmax, sigma0/sigma_v and every threshold keep EstimatorOptions::psf,
  // which should be the field's average PSF. Null: EstimatorOptions::psf everywhere. Not owned.
  const psf::PsfModel* psf_model = nullptr;
};

struct ProcessSummary {
  EstimatorSummary estimator;  // sigma0, sigma_v, kmax/klim, effective thresholds (a copy)
  std::size_t detections = 0;  // rows
  std::size_t w_positive = 0;
  std::size_t flagged = 0;     // rows with non-finite moments, zero-weighted (FpfsRow::flag)
  bool forced = false;
  int patches = 0;             // 0 with forced positions
  int threads = 0;
  Renoising::Kind renoising = Renoising::Kind::kNone;
  std::uint64_t seed = 0;      // with Kind::kSeed
  double noise_seconds = 0;    // generating the seeded noise image
  double detection_seconds = 0;
  double measurement_seconds = 0;
  double total_seconds = 0;
};

struct Result {
  std::vector<FpfsRow> rows;
  std::vector<ExtraShapes> extra;      // one per extra kernel, aligned with rows
  std::vector<Modes> modes;            // keep_modes: x = g (+ y)
  std::vector<Modes> noise_modes;      // keep_modes and renoising: y
  std::vector<std::int64_t> psf_cells; // with ProcessOptions::psf_model: its cell() per row
  ProcessSummary summary;
};

// FITS header cards (keys FP*, <= 8 characters) with every effective value of the estimator and,
// if given, of the run: npix, sigma_h, kmax steps and klim (also of the extra kernels), V and the 2V
// used for sigma, sigma0, sigma_v, zero point and ratio, all cuts (c0, m00_min, omega_m00, m00_max,
// r2_min, omega_r2, v_min, omega_v, pthres, the detection cuts), the renoising mode and seed, counts.
void add_header_cards(io::Header& header, const EstimatorSummary& estimator, const ProcessSummary* run = nullptr);

class Estimator {
 public:
  // kInvalidArgument for bad settings, PSF (not npix x npix, not square or even, non-finite, sum <= 0,
  // P(0) not real), pixel scale, variance or noise spectrum.
  explicit Estimator(EstimatorOptions options);

  const EstimatorSummary& summary() const { return summary_; }
  const EstimatorOptions& options() const { return options_; }
  const ModeCovariance& covariance() const { return covariance_; }  // 24 x 24, with 2V

  // Detects (unless `forced` is given) and measures. kInvalidArgument for an image smaller than
  // max(npix, 2 bound + 1) on a side, non-finite pixels (counted), a noise image of another shape
  // or with non-finite pixels, forced positions that are not finite or fall outside the image;
  // kCancelled when options.stop is requested.
  Result process(const core::ImageD& image, const Renoising& renoising = Renoising::none(),
                 const std::vector<Position>* forced = nullptr, const ProcessOptions& options = {}) const;

  // The two stages on their own (inputs validated the same way); `noise` may be null. measure()'s
  // summary has the counts and thread count but no timings.
  std::vector<Position> detect(const core::ImageD& image, const core::ImageD* noise, const ProcessOptions& options = {}) const;
  Result measure(const core::ImageD& image, const core::ImageD* noise, const std::vector<Position>& positions,
                 const ProcessOptions& options = {}) const;

 private:
  struct PsfFactors {
    std::vector<Complex> image, noise;  // w/P and w/rot90(P) at a kernel's points
  };
  struct Kernel {
    KernelSummary summary;
    SparseKernels points;  // kernels at the k points inside both cuts (of the average PSF)
    PsfFactors factors;    // of the average PSF
  };
  // The factors of every kernel (base first, then the extra ones) for another PSF, with the k cuts
  // of the average PSF (AnaCal's deconvolve_filter with the task's kmax). kInvalidArgument for a PSF
  // that is not npix x npix, finite, of positive sum, with a real P(0).
  std::vector<PsfFactors> factors_for(const core::ImageD& psf) const;
  void check_image(const core::ImageD& image, const core::ImageD* noise) const;
  std::vector<Position> detect_checked(const core::ImageD& image, const core::ImageD* noise, int threads,
                                       const std::stop_token& stop, int& patches,
                                       core::Progress* progress = nullptr) const;
  Result measure_checked(const core::ImageD& image, const core::ImageD* noise, const std::vector<Position>& positions,
                         int threads, const ProcessOptions& options) const;

  EstimatorOptions options_;
  EstimatorSummary summary_;
  ModeCovariance covariance_;
  Kernel base_;
  std::vector<Kernel> extra_;
  std::optional<PatchDetector> detector_;
};

}  // namespace anacal::fpfs
