#include "anacal/fpfs/estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <unordered_map>

#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "anacal/core/fft.h"
#include "anacal/core/number_text.h"
#include "anacal/core/threads.h"
#include "anacal/fpfs/noise_image.h"
#include "anacal/fpfs/psf_fourier.h"
#include "parallel.h"

namespace anacal::fpfs {
namespace {

using Clock = std::chrono::steady_clock;

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

void require_finite_positive(double v, const std::string& what) {
  if (!(v > 0) || !std::isfinite(v)) invalid(what + " must be positive and finite, got " + core::format_significant(v, 10));
}

void require_finite(double v, const std::string& what) {
  if (!std::isfinite(v)) invalid(what + " must be finite, got " + core::format_significant(v, 10));
}

// NaN and Inf are the doubles whose exponent bits are all set; the bit test vectorises.
std::size_t count_nonfinite(const core::ImageD& image) {
  constexpr std::uint64_t kExponent = 0x7FF0000000000000ull;
  const double* v = image.data();
  std::size_t n = 0;
  for (std::size_t k = 0; k < image.size(); ++k) {
    std::uint64_t bits;
    std::memcpy(&bits, v + k, sizeof bits);
    n += (bits & kExponent) == kExponent;
  }
  return n;
}

std::string size_text(const core::ImageD& image) { return std::to_string(image.nx()) + "x" + std::to_string(image.ny()); }

void validate_settings(const config::FpfsSettings& s) {
  if (s.npix < 16 || s.npix > PatchGrid::kPatch || s.npix % 2 != 0)
    invalid("fpfs.npix must be even and in [16, " + std::to_string(PatchGrid::kPatch) + "] (the detection patch), got " +
            std::to_string(s.npix));
  require_finite_positive(s.sigma_shapelets, "fpfs.sigma_shapelets");
  if (!(s.kmax_thres > 0 && s.kmax_thres < 1)) invalid("fpfs.kmax_thres must be in (0, 1), got " + core::format_significant(s.kmax_thres, 10));
  if (s.bound < 0) invalid("fpfs.bound must be >= 0, got " + std::to_string(s.bound));
  require_finite(s.sigma_shapelets1, "fpfs.sigma_shapelets1");
  require_finite(s.sigma_shapelets2, "fpfs.sigma_shapelets2");
  require_finite(s.fthres, "fpfs.fthres");
  require_finite(s.pthres, "fpfs.pthres");
  require_finite_positive(s.omega_r2, "fpfs.omega_r2");
  require_finite_positive(s.omega_v, "fpfs.omega_v");
  require_finite(s.r2_min, "fpfs.r2_min");
  require_finite(s.v_min, "fpfs.v_min");
  require_finite(s.snr_min, "fpfs.snr_min");
  require_finite(s.c0, "fpfs.c0");
  if (s.m00_max) require_finite(*s.m00_max, "fpfs.m00_max");
}

void validate_psf(const core::ImageD& psf, int npix) {
  if (psf.nx() != psf.ny()) invalid("PSF image must be square, got " + size_text(psf));
  if (psf.nx() % 2 != 0) invalid("PSF image size must be even, got " + size_text(psf));
  if (psf.nx() != npix)
    invalid("PSF image must be npix x npix = " + std::to_string(npix) + "x" + std::to_string(npix) + ", got " +
            size_text(psf) + " (psf::prepare_psf_image crops or pads it about its centre)");
  if (const std::size_t bad = count_nonfinite(psf)) invalid("PSF image has " + std::to_string(bad) + " non-finite pixels");
  double sum = 0;
  for (double v : psf.values()) sum += v;
  if (!(sum > 0)) invalid("PSF image sum must be > 0, got " + core::format_significant(sum, 10));
}

}  // namespace

std::string to_string(Renoising::Kind kind) {
  switch (kind) {
    case Renoising::Kind::kNone: return "none";
    case Renoising::Kind::kImage: return "image";
    case Renoising::Kind::kSeed: return "seed";
  }
  return "unknown";
}

void add_header_cards(io::Header& h, const EstimatorSummary& e, const ProcessSummary* run) {
  h.set("FPNPIX", e.npix, "FPFS stamp size (pixels)");
  h.set("FPSIGH", e.kernel.sigma_arcsec, "FPFS kernel sigma_h (arcsec)");
  h.set("FPKSTEPS", e.kernel.kmax.steps, "FPFS k cut in steps of 2 pi / npix");
  h.set("FPKLIM", e.kernel.kmax.klim, "FPFS k cut (rad/arcsec)");
  for (std::size_t k = 0; k < e.extra_kernels.size() && k < 9; ++k) {
    const std::string n = std::to_string(k + 1);
    h.set("FPSIGH" + n, e.extra_kernels[k].sigma_arcsec, "extra FPFS kernel sigma_h (arcsec)");
    h.set("FPKSTEP" + n, e.extra_kernels[k].kmax.steps, "its k cut in steps");
  }
  h.set("FPPIXSC", e.pixel_scale, "pixel scale (arcsec/pixel)");
  h.set("FPNOISEV", e.noise_variance, "image noise variance per pixel");
  h.set("FPCOVVAR", e.covariance_variance, "variance used for the mode noise (2V)");
  h.set("FPWHITE", e.white_noise, "mode noise from white noise");
  h.set("FPSIGMA0", e.sigmas.sigma0, "noise sigma of M00 (arcsec-2)");
  h.set("FPSIGMAV", e.sigmas.sigma_v, "noise sigma of v_i (arcsec-2)");
  h.set("FPMAGZP", e.mag_zero, "magnitude zero point");
  h.set("FPZPRAT", e.zero_point_ratio, "10^((mag_zero - 30)/2.5)");
  h.set("FPPSFSUM", e.psf_sum, "sum of the PSF image");
  h.set("FPC0", e.cuts.c0, "C in e = M22/(M00 + C) (arcsec-2)");
  h.set("FPM00MIN", e.cuts.m00_min, "lower M00 cut centre (arcsec-2)");
  h.set("FPOMM00", e.cuts.omega_m00, "M00 cut half width (arcsec-2)");
  if (e.cuts.m00_max) h.set("FPM00MAX", *e.cuts.m00_max, "upper M00 cut centre (arcsec-2)");
  else h.set("FPM00MAX", "none", "no upper M00 cut");
  h.set("FPR2MIN", e.cuts.r2_min, "size cut r2_min");
  h.set("FPOMR2", e.cuts.omega_r2, "size cut omega_r2 (arcsec-2)");
  h.set("FPVMIN", e.cuts.v_min, "peak cut v_min (arcsec-2)");
  h.set("FPOMV", e.cuts.omega_v, "peak cut omega_v (arcsec-2)");
  h.set("FPPTHRES", e.cuts.pthres, "detection weight threshold");
  h.set("FPDETMIN", e.detection.min_value, "detection: smoothed pixel > this");
  h.set("FPDETW", e.detection.min_wdet, "detection: neighbour product > this");
  h.set("FPBOUND", e.detection.bound, "detection: distance from the edges (pixels)");
  if (!run) return;
  h.set("FPRENOIS", to_string(run->renoising), "renoising: none, image or seed");
  if (run->renoising == Renoising::Kind::kSeed)
    h.set("FPSEED", std::to_string(run->seed), "renoising noise seed (noise_image.h generator)");
  h.set("FPFORCED", run->forced, "forced positions (no detection)");
  h.set("FPNDET", static_cast<std::int64_t>(run->detections), "rows");
  h.set("FPNWPOS", static_cast<std::int64_t>(run->w_positive), "rows with fpfs_w > 0");
  h.set("FPNFLAG", static_cast<std::int64_t>(run->flagged), "rows flagged: non-finite moments, zero weight");
}

Estimator::Estimator(EstimatorOptions options) : options_(std::move(options)) {
  const auto t0 = Clock::now();
  const config::FpfsSettings& s = options_.fpfs;
  validate_settings(s);
  validate_psf(options_.psf, s.npix);
  require_finite_positive(options_.pixel_scale, "pixel scale");
  require_finite_positive(options_.noise_variance, "noise variance");
  require_finite(options_.mag_zero, "mag_zero");
  const double scale = options_.pixel_scale;
  const int n = s.npix;

  EstimatorSummary& sum = summary_;
  sum.npix = n;
  sum.pixel_scale = scale;
  sum.noise_variance = options_.noise_variance;
  sum.covariance_variance = options_.noise_variance * 2.0;
  sum.mag_zero = options_.mag_zero;
  sum.zero_point_ratio = config::zero_point_ratio(options_.mag_zero);
  sum.white_noise = !options_.noise_power.has_value();
  for (double v : options_.psf.values()) sum.psf_sum += v;

  const HalfPlane p = psf_transform(options_.psf);
  const HalfPlane p_rot = rotate90(p);
  const HalfPlane p_power = power_spectrum(p);

  auto build_kernel = [&](double sigma, bool detection_modes) {
    Kernel k;
    k.summary.sigma_arcsec = sigma;
    k.summary.kmax = find_kmax(p_power, scale, sigma, s.kmax_thres);
    const KernelBank bank = make_kernels(n, scale, sigma, k.summary.kmax, detection_modes);
    const HalfPlane deconv = deconvolution_factors(p, scale, k.summary.kmax.klim);
    k.points = SparseKernels(bank, deconv);
    k.factors.image = k.points.point_factors(deconv);
    k.factors.noise = k.points.point_factors(deconvolution_factors(p_rot, scale, k.summary.kmax.klim));
    k.summary.num_k_points = k.points.num_points();
    return std::make_pair(std::move(k), bank);
  };
  auto [base, base_bank] = build_kernel(s.sigma_shapelets, true);
  base_ = std::move(base);
  sum.kernel = base_.summary;
  for (double sigma : {s.sigma_shapelets1, s.sigma_shapelets2}) {
    if (!(sigma > 0)) continue;
    extra_.push_back(build_kernel(sigma, false).first);
    sum.extra_kernels.push_back(extra_.back().summary);
  }

  covariance_ = mode_covariance(base_bank, p_power, sum.covariance_variance,
                                options_.noise_power ? &*options_.noise_power : nullptr);
  sum.sigmas = noise_sigmas(covariance_);
  const double sigma0 = sum.sigmas.sigma0, sigma_v = sum.sigmas.sigma_v;

  // Thresholds (docs/design/fpfs.md §10): absolute values at zero point 30 times the zero-point ratio
  // (AnaCal 0.7.1 also scales the dimensionless r2_min, pitfall 7), or multiples of sigma.
  SelectionCuts& c = sum.cuts;
  if (s.threshold_units == config::ThresholdUnits::kAbsolute) {
    const double ratio = sum.zero_point_ratio;
    c.c0 = s.c0 * ratio;
    c.r2_min = s.r2_min * ratio;
    c.omega_r2 = s.omega_r2 * ratio;
    c.v_min = s.v_min * ratio;
    c.omega_v = s.omega_v * ratio;
  } else {
    c.c0 = s.c0 * sigma0;
    c.r2_min = s.r2_min;
    c.omega_r2 = s.omega_r2 * sigma0;
    c.v_min = s.v_min * sigma_v;
    c.omega_v = s.omega_v * sigma_v;
  }
  c.m00_min = s.snr_min * sigma0;
  c.omega_m00 = 1.6 * sigma0;
  c.m00_max = s.m00_max;
  c.pthres = s.pthres;
  c.omega_det = 0.04;

  DetectionCuts& d = sum.detection;
  const double s2 = scale * scale;
  d.min_value = s.fthres * (sigma0 * s2);
  d.v_min = c.v_min * s2;
  d.omega_v = c.omega_v * s2;
  d.min_wdet = s.pthres - 0.04 - 0.02;
  if (std::abs(d.min_wdet) < 1e-10) d.min_wdet = 0;
  if (d.min_wdet < 0) invalid("fpfs.pthres must be >= 0.06 (the candidate cut is pthres - 0.06), got " + core::format_significant(s.pthres, 10));
  d.bound = s.bound;

  detector_.emplace(options_.psf, scale, s.sigma_shapelets, base_.summary.kmax.klim, true);
  // Plan the FFTs now rather than inside the first (timed, threaded) process() call.
  core::Fft2D::get(n, n);
  core::Fft2D::get(PatchGrid::kPatch, PatchGrid::kPatch);
  sum.setup_seconds = core::seconds_since(t0);
}

std::vector<Estimator::PsfFactors> Estimator::factors_for(const core::ImageD& psf) const {
  validate_psf(psf, summary_.npix);
  const HalfPlane p = psf_transform(psf);
  const HalfPlane p_rot = rotate90(p);
  std::vector<PsfFactors> out;
  auto add = [&](const Kernel& k) {
    const double klim = k.summary.kmax.klim;
    out.push_back({k.points.point_factors(deconvolution_factors(p, summary_.pixel_scale, klim)),
                   k.points.point_factors(deconvolution_factors(p_rot, summary_.pixel_scale, klim))});
  };
  add(base_);
  for (const Kernel& k : extra_) add(k);
  return out;
}

void Estimator::check_image(const core::ImageD& image, const core::ImageD* noise) const {
  const std::int64_t min_side = std::max<std::int64_t>(summary_.npix, 2 * static_cast<std::int64_t>(options_.fpfs.bound) + 1);
  if (image.nx() < min_side || image.ny() < min_side)
    invalid("image is " + size_text(image) + " pixels; each side must be at least " + std::to_string(min_side) +
            " (max(npix = " + std::to_string(summary_.npix) + ", 2 bound + 1 = " +
            std::to_string(2 * options_.fpfs.bound + 1) + "))");
  if (const std::size_t bad = count_nonfinite(image)) invalid("image has " + std::to_string(bad) + " non-finite pixels");
  if (noise) {
    if (noise->nx() != image.nx() || noise->ny() != image.ny())
      invalid("noise image is " + size_text(*noise) + " but the image is " + size_text(image));
    if (const std::size_t bad = count_nonfinite(*noise))
      invalid("noise image has " + std::to_string(bad) + " non-finite pixels");
  }
}

std::vector<Position> Estimator::detect(const core::ImageD& image, const core::ImageD* noise,
                                        const ProcessOptions& options) const {
  check_image(image, noise);
  int patches = 0;
  return detect_checked(image, noise, core::resolve_threads(options.threads), options.stop, patches);
}

std::vector<Position> Estimator::detect_checked(const core::ImageD& image, const core::ImageD* noise, int threads,
                                                const std::stop_token& stop, int& patches,
                                                core::Progress* progress) const {
  const PatchGrid grid = make_patch_grid(image.ny(), image.nx());
  patches = grid.count();
  std::vector<std::vector<Position>> found(grid.count());
  threads = std::min(threads, grid.count());
  std::vector<PatchDetector::Workspace> workspaces;
  for (int t = 0; t < threads; ++t) workspaces.push_back(detector_->make_workspace());
  detail::parallel_for(grid.count(), threads, stop, "detection", progress, [&](std::size_t item, int worker) {
    const int j = static_cast<int>(item) / grid.cols, i = static_cast<int>(item) % grid.cols;
    PatchDetector::Workspace& ws = workspaces[worker];
    detector_->smooth(image, noise, grid, j, i, ws);
    PatchDetector::find_candidates(grid, j, i, summary_.detection, ws.real.data(), found[item]);
  });
  std::vector<Position> out;
  for (const auto& f : found) out.insert(out.end(), f.begin(), f.end());
  return out;
}

Result Estimator::measure(const core::ImageD& image, const core::ImageD* noise, const std::vector<Position>& positions,
                          const ProcessOptions& options) const {
  check_image(image, noise);
  return measure_checked(image, noise, positions, core::resolve_threads(options.threads), options);
}

Result Estimator::measure_checked(const core::ImageD& image, const core::ImageD* noise,
                                  const std::vector<Position>& positions, int threads,
                                  const ProcessOptions& options) const {
  // Stamps are taken about the rounded position (std::round: halves away from zero, as AnaCal).
  for (std::size_t k = 0; k < positions.size(); ++k) {
    const Position& p = positions[k];
    const bool finite = std::isfinite(p.y) && std::isfinite(p.x);
    const double yr = finite ? std::round(p.y) : 0, xr = finite ? std::round(p.x) : 0;
    if (!finite || yr < 0 || yr >= static_cast<double>(image.ny()) || xr < 0 || xr >= static_cast<double>(image.nx())) {
      invalid("forced position " + std::to_string(k) + " (y = " + core::format_significant(p.y, 10) + ", x = " + core::format_significant(p.x, 10) +
              ") is outside the " + size_text(image) + " image");
    }
  }
  const int n = summary_.npix;
  Result result;
  result.rows.resize(positions.size());
  for (const Kernel& k : extra_) {
    ExtraShapes e;
    e.prefix = "fpfs" + std::to_string(result.extra.size() + 1) + "_";
    e.sigma_arcsec = k.summary.sigma_arcsec;
    e.shapes.resize(positions.size());
    result.extra.push_back(std::move(e));
  }
  // The extra kernels are numbered by their setting (fpfs1_ = sigma_shapelets1) even if only the second is on.
  if (extra_.size() == 1 && !(options_.fpfs.sigma_shapelets1 > 0)) result.extra[0].prefix = "fpfs2_";
  if (options.keep_modes) {
    result.modes.resize(positions.size());
    if (noise) result.noise_modes.resize(positions.size());
  }

  // The PSF factors of each source: the average PSF's, or one set per distinct cell of the model,
  // numbered in order of first appearance (so the result does not depend on the thread count).
  std::vector<const std::vector<PsfFactors>*> source_factors(positions.size(), nullptr);
  std::vector<std::vector<PsfFactors>> cell_factors;
  std::vector<PsfFactors> average;
  average.push_back(base_.factors);
  for (const Kernel& k : extra_) average.push_back(k.factors);
  if (const psf::PsfModel* model = options.psf_model) {
    if (model->npix() != n)
      invalid("the PSF model's images are " + std::to_string(model->npix()) + "x" + std::to_string(model->npix()) +
              " but the stamp is npix x npix = " + std::to_string(n) + "x" + std::to_string(n));
    result.psf_cells.resize(positions.size());
    std::unordered_map<std::int64_t, std::size_t> slot_of_cell;  // a key per source is allowed too
    std::vector<std::size_t> slot(positions.size());
    for (std::size_t k = 0; k < positions.size(); ++k) {
      if (options.stop.stop_requested()) core::fail(core::ErrorCode::kCancelled, "FPFS processing cancelled");
      const auto xi = static_cast<std::int64_t>(std::round(positions[k].x));
      const auto yi = static_cast<std::int64_t>(std::round(positions[k].y));
      const std::int64_t cell = model->cell(xi, yi);
      result.psf_cells[k] = cell;
      const auto [it, added] = slot_of_cell.try_emplace(cell, cell_factors.size());
      if (added) {
        try {
          cell_factors.push_back(factors_for(model->at(xi, yi)));
        } catch (const core::Error& e) {
          invalid("PSF model " + model->describe() + ", cell " + std::to_string(cell) + " (at x = " +
                  std::to_string(xi) + ", y = " + std::to_string(yi) + "): " + e.what());
        }
      }
      slot[k] = it->second;
    }
    for (std::size_t k = 0; k < positions.size(); ++k) source_factors[k] = &cell_factors[slot[k]];
  } else {
    std::fill(source_factors.begin(), source_factors.end(), &average);
  }

  struct Workspace {
    core::FftwArray<double> real;
    core::FftwArray<Complex> half;
    SparseKernels::Workspace sparse;
  };
  const core::Fft2D& fft = core::Fft2D::get(n, n);
  constexpr std::size_t kBatch = 32;
  const std::size_t batches = (positions.size() + kBatch - 1) / kBatch;
  threads = static_cast<int>(std::min<std::size_t>(threads, std::max<std::size_t>(batches, 1)));
  std::vector<Workspace> workspaces;
  for (int t = 0; t < threads; ++t) workspaces.push_back({fft.make_real(), fft.make_half(), {}});

  const SelectionCuts& cuts = summary_.cuts;
  detail::parallel_for(batches, threads, options.stop, "measurement", options.progress,
                       [&](std::size_t batch, int worker) {
    Workspace& ws = workspaces[worker];
    const std::size_t end = std::min(positions.size(), (batch + 1) * kBatch);
    for (std::size_t k = batch * kBatch; k < end; ++k) {
      const Position& pos = positions[k];
      const double yr = std::round(pos.y), xr = std::round(pos.x);
      const auto yi = static_cast<std::int64_t>(yr), xi = static_cast<std::int64_t>(xr);
      const double dy = pos.y - yr, dx = pos.x - xr;

      const std::vector<PsfFactors>& f = *source_factors[k];  // [0] base kernel, [1 + e] extra e
      Modes x{}, y{};
      std::vector<Modes> extra_x(extra_.size(), Modes{}), extra_y(extra_.size(), Modes{});
      extract_stamp(image, yi, xi, n, ws.real.data());
      fft.forward(ws.real.data(), ws.half.data());
      base_.points.measure(ws.half.data(), dy, dx, f[0].image, x.data(), ws.sparse);
      for (std::size_t e = 0; e < extra_.size(); ++e) extra_[e].points.measure(ws.half.data(), dy, dx, f[1 + e].image, extra_x[e].data(), ws.sparse);
      if (noise) {
        extract_stamp(*noise, yi, xi, n, ws.real.data());
        fft.forward(ws.real.data(), ws.half.data());
        base_.points.measure(ws.half.data(), dy, dx, f[0].noise, y.data(), ws.sparse);
        for (std::size_t e = 0; e < extra_.size(); ++e) extra_[e].points.measure(ws.half.data(), dy, dx, f[1 + e].noise, extra_y[e].data(), ws.sparse);
        // Renoised values x = g + y (the noise is doubled).
        for (int z = 0; z < kNumModes; ++z) x[z] += y[z];
        for (std::size_t e = 0; e < extra_.size(); ++e)
          for (int z = 0; z < kNumShapeletModes; ++z) extra_x[e][z] += extra_y[e][z];
      }
      result.rows[k] = make_row(pos, x, noise ? &y : nullptr, cuts, summary_.kernel.sigma_arcsec, summary_.sigmas.sigma0);
      std::vector<FpfsShape*> extra_shapes;
      for (std::size_t e = 0; e < extra_.size(); ++e) {
        result.extra[e].shapes[k] = make_shape(extra_x[e], noise ? &extra_y[e] : nullptr, cuts.c0);
        extra_shapes.push_back(&result.extra[e].shapes[k]);
      }
      flag_non_finite(result.rows[k], extra_shapes);
      if (options.keep_modes) {
        result.modes[k] = x;
        if (noise) result.noise_modes[k] = y;
      }
    }
  });
  for (const FpfsRow& r : result.rows) {
    result.summary.w_positive += r.w > 0;
    result.summary.flagged += r.flag != 0;
  }
  result.summary.detections = result.rows.size();
  result.summary.threads = threads;
  result.summary.estimator = summary_;
  return result;
}

Result Estimator::process(const core::ImageD& image, const Renoising& renoising, const std::vector<Position>* forced,
                          const ProcessOptions& options) const {
  const auto t0 = Clock::now();
  const int threads = core::resolve_threads(options.threads);
  if (renoising.kind() == Renoising::Kind::kImage && !renoising.noise_image())
    invalid("renoising with an image needs a noise image");
  check_image(image, renoising.noise_image());
  if (options.stop.stop_requested()) core::fail(core::ErrorCode::kCancelled, "FPFS processing cancelled");

  ProcessSummary summary;
  summary.renoising = renoising.kind();
  summary.forced = forced != nullptr;
  core::ImageD generated;
  const core::ImageD* noise = renoising.noise_image();
  if (const auto* masked = renoising.masked_pixels(); masked && (masked->nx() != image.nx() || masked->ny() != image.ny()))
    invalid("the mask of the generated noise is " + std::to_string(masked->nx()) + "x" + std::to_string(masked->ny()) +
            " but the image is " + size_text(image));
  if (renoising.kind() == Renoising::Kind::kSeed) {
    const auto tn = Clock::now();
    summary.seed = renoising.seed_value();
    generated = generate_noise_image(image.ny(), image.nx(), options_.noise_variance, summary.seed, threads,
                                     options.progress);
    if (const auto* masked = renoising.masked_pixels()) {
      const std::uint8_t* m = masked->data();
      double* v = generated.data();
      for (std::size_t k = 0; k < generated.size(); ++k)
        if (m[k]) v[k] = 0.0;
    }
    noise = &generated;
    summary.noise_seconds = core::seconds_since(tn);
  }

  const auto td = Clock::now();
  std::vector<Position> detections;
  if (!forced) detections = detect_checked(image, noise, threads, options.stop, summary.patches, options.progress);
  summary.detection_seconds = core::seconds_since(td);

  const auto tm = Clock::now();
  Result result = measure_checked(image, noise, forced ? *forced : detections, threads, options);
  summary.measurement_seconds = core::seconds_since(tm);
  summary.detections = result.summary.detections;
  summary.w_positive = result.summary.w_positive;
  summary.flagged = result.summary.flagged;
  summary.threads = threads;
  summary.estimator = summary_;
  summary.total_seconds = core::seconds_since(t0);
  result.summary = summary;
  return result;
}

}  // namespace anacal::fpfs
