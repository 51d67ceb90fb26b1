#include "anacal/pipeline/measure.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <iomanip>
#include <optional>
#include <sstream>
#include <thread>
#include <tuple>

#include "anacal/config/config_builder.h"
#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "anacal/core/input_file.h"
#include "anacal/core/number_text.h"
#include "anacal/core/sha256.h"
#include "anacal/core/threads.h"
#include "anacal/fpfs/detect.h"
#include "anacal/psf/grid_psf.h"
#include "anacal/psf/psf_factory.h"

namespace anacal::pipeline {

std::string card_text(std::string_view text) {
  std::string out(text);
  for (char& c : out)
    if (c < 32 || c > 126) c = '?';  // also every byte of a UTF-8 sequence (FITS cards are ASCII)
  return out;
}
namespace {

using Clock = std::chrono::steady_clock;

std::string basename(const std::string& path) { return card_text(std::filesystem::path(path).filename().string()); }

void add_provenance(io::Header& h, const MeasureRequest& req, const MeasureOutcome& out, const std::string& image_sha,
                    const std::string& noise_sha, const std::string& psf_sha) {
  const config::FpfsSettings& f = req.settings.fpfs;
  const fpfs::EstimatorSummary& e = out.estimator;
  h.set("CONFSHA", config::settings_sha256(req.settings), "SHA-256 of the effective configuration");
  h.set("PRESET", f.preset, "estimator preset");
  h.set("THRUNITS", f.threshold_units == config::ThresholdUnits::kSigma ? "sigma" : "absolute",
        "units of c0, omega_r2, v_min, omega_v");
  h.set("NPIX", f.npix, "stamp size [pix]");
  h.set("SIGMA_SH", f.sigma_shapelets, "[arcsec] shapelet kernel scale sigma_h");
  h.set("KMAXTHR", f.kmax_thres, "kmax threshold");
  h.set("BOUND", f.bound, "[pix] minimum distance of detections from the edges");
  h.set("PTHRES", f.pthres, "detection weight threshold");
  h.set("FTHRES", f.fthres, "detection threshold in sigma0 s^2");
  h.set("SNR_MIN", f.snr_min, "lower M00 cut in sigma0");
  h.set("R2_MIN", f.r2_min, "size cut r_min (setting)");
  h.set("OMEGA_R2", f.omega_r2, "size cut width (setting)");
  h.set("V_MIN", f.v_min, "neighbour cut centre (setting)");
  h.set("OMEGA_V", f.omega_v, "neighbour cut width (setting)");
  h.set("C0", f.c0, "ellipticity constant C (setting)");
  if (f.m00_max) {
    h.set("M00_MAX", *f.m00_max, "upper M00 cut (not rescaled by MAGZERO)");
  } else {
    h.set("M00_MAX", "none", "upper M00 cut disabled");
  }
  h.set("SIGMA_S1", f.sigma_shapelets1, "[arcsec] extra kernel 1 (<= 0: off)");
  h.set("SIGMA_S2", f.sigma_shapelets2, "[arcsec] extra kernel 2 (<= 0: off)");
  h.set("MAGZERO", e.mag_zero, "magnitude zero point");
  h.set("PIXSCALE", out.observation.pixel_scale, "[arcsec/pixel] pixel scale");
  h.set("PIXSRC", out.observation.pixel_scale_source, "where the pixel scale came from");
  h.set("NOISEVAR", out.observation.noise_variance, "per-pixel noise variance V");
  h.set("NOISESRC", out.observation.noise_variance_source, "where the noise variance came from");
  // The effective values the estimator used (FP* cards: sigma0, k cut, cuts, counts).
  fpfs::add_header_cards(h, e, &out.process);
  h.set("RENOISE", fpfs::to_string(out.process.renoising), "renoising: image, seed or none");
  if (req.renoise == RenoiseMode::kNoiseImage) {
    h.set("NOISEIMG", basename(req.noise_image_path), "renoising noise image");
    h.set("NOISESHA", noise_sha, "SHA-256 of the noise image file");
  } else if (req.renoise == RenoiseMode::kSeed) {
    h.set("RENOSEED", static_cast<std::int64_t>(req.noise_seed), "seed of the generated renoising noise");
  }
  h.set("IMAGE", basename(req.image_path), "measured image");
  h.set("IMAGESHA", image_sha, "SHA-256 of the image file");
  h.set("IMAGEHDU", out.hdu_index, "HDU of the image (0 = primary)");
  h.set("IMAGENX", out.nx, "[pix] image width");
  h.set("IMAGENY", out.ny, "[pix] image height");
  h.set("PSF", card_text(out.psf_description), "PSF used");
  h.set("PSFSHA", psf_sha, "SHA-256 of the prepared PSF pixels");
  h.set("RESPONSE", "R_ii = fpfs_dw_dgi fpfs_ei + fpfs_w fpfs_dei_dgi", "total shear response per row");
}

// The PSF grid's provenance (docs/cli.md "PSF grid"): its files, their SHA-256 and its cells.
void add_psf_grid_provenance(io::Header& h, const psf::GridPsfFile& grid) {
  const psf::GridLayout& g = grid.model.layout();
  h.set("PSFGRID", basename(grid.layout_path), "PSF grid layout (JSON): per-source measurement PSF");
  if (!grid.layout_sha256.empty()) h.set("PSFGJSHA", grid.layout_sha256, "SHA-256 of the PSF grid layout file");
  h.set("PSFGCUBE", basename(grid.cube_path), "PSF grid cube (FITS, plane c = iy * PSFGNX + ix)");
  h.set("PSFGCSHA", grid.cube_sha256, "SHA-256 of the PSF grid cube file");
  h.set("PSFGNX", g.n_cells_x, "PSF grid cells along x");
  h.set("PSFGNY", g.n_cells_y, "PSF grid cells along y");
  h.set("PSFGRULE", "nearest cell at the detection pixel", "x_edges[ix] <= x < x_edges[ix+1], clamped");
  h.set("PSFGUSE", "measurement only", "detection, kmax, sigma0, cuts: the PSF card's PSF");
}

// Only for FITS files: for other bytes the reader's "not a FITS file" is the better message.
void check_fits_blocks(const core::InputFile& file, const std::string& what) {
  if (file.size() % 2880 != 0 && file.starts_with("SIMPLE  ="))
    core::fail(core::ErrorCode::kDataLoss, what + " " + file.path() + ": " + std::to_string(file.size()) +
                                               " bytes is not a whole number of 2880-byte FITS blocks (truncated file)");
}

}  // namespace

void check_fits_input(const std::string& path, const std::string& what) {
  check_fits_blocks(core::InputFile(path, what), what);
}

std::string default_catalogue_path(const std::string& image_path, const std::string& extension) {
  std::filesystem::path p(image_path);
  std::string stem = p.filename().string();
  for (const char* ext : {".fits.fz", ".fits", ".fit", ".fts"}) {
    const std::string e(ext);
    if (stem.size() > e.size() && stem.compare(stem.size() - e.size(), e.size(), e) == 0) {
      stem.resize(stem.size() - e.size());
      break;
    }
  }
  return (p.parent_path() / (stem + "_anacal" + extension)).string();
}

bool has_psf_grid(const MeasureRequest& req) {
  return !req.psf_grid_path.empty() || !req.psf_grid_typed.cube_path.empty();
}

psf::GridPsfFile read_request_psf_grid(const MeasureRequest& req) {
  if (!req.psf_grid_path.empty()) return psf::read_grid_psf(req.psf_grid_path, req.settings.fpfs.npix);
  const MeasureRequest::TypedPsfGrid& t = req.psf_grid_typed;
  return psf::load_grid_psf(t.layout, t.cube_path, req.settings.fpfs.npix, t.origin, t.cube_sha256);
}

MeasureOutcome measure_image(const MeasureRequest& req) {
  const auto t0 = Clock::now();
  MeasureOutcome out;
  if (req.progress) req.progress->begin("read", 0);
  // Every input file is opened and checked to be a regular file (on the descriptor) before any
  // read: a FIFO or a device such as /dev/zero would block or never end.
  const bool with_noise_image = req.renoise == RenoiseMode::kNoiseImage;
  if (with_noise_image && req.noise_image_path.empty())
    core::fail(core::ErrorCode::kInvalidArgument, "renoising from an image needs a noise image path");
  // FITS files are whole 2880-byte blocks: one cut anywhere else is truncated, even where the HDU
  // read happens to be complete (anacald refuses such uploads the same way).
  check_fits_input(req.image_path, "image");
  if (with_noise_image) check_fits_input(req.noise_image_path, "noise image");
  if (req.settings.observation.psf.model == "image") check_fits_input(req.settings.observation.psf.file, "PSF");
  // Each input is read once: its SHA-256 for the provenance header is computed from the same reads
  // that fill the pixels (io::read_image, ImageReadOptions::file_sha256), on a second thread, unless
  // the caller already verified it (an upload). The noise image is read beside the image.
  std::string image_sha = req.image_sha256, noise_sha = req.noise_image_sha256;
  std::int64_t image_nonfinite = 0;
  io::ImageReadOptions read;
  read.hdu = req.hdu;
  read.max_pixels = req.max_pixels;
  read.allow_nonfinite = true;  // NaN/Inf pixels are masked (prepare_mask), not fatal
  read.file_sha256 = image_sha.empty() ? &image_sha : nullptr;
  read.nonfinite_pixels = &image_nonfinite;
  std::future<io::FitsImage> noise_read;
  if (with_noise_image) {
    io::ImageReadOptions nread;
    nread.max_pixels = req.max_pixels;
    nread.allow_nonfinite = true;  // masked pixels are zeroed below; the estimator refuses any left
    nread.file_sha256 = noise_sha.empty() ? &noise_sha : nullptr;
    noise_read = std::async(std::launch::async, [&req, nread] { return io::read_image(req.noise_image_path, nread); });
  }
  // The image's error first when both fail (the noise read is waited for either way).
  std::exception_ptr image_error;
  io::FitsImage image;
  try {
    image = io::read_image(req.image_path, read);
  } catch (...) {
    image_error = std::current_exception();
  }
  io::FitsImage noise;
  if (with_noise_image) {
    try {
      noise = noise_read.get();
    } catch (...) {
      if (!image_error) throw;
    }
  }
  if (image_error) std::rethrow_exception(image_error);
  out.nx = image.pixels.nx();
  out.ny = image.pixels.ny();
  out.hdu_index = image.hdu_index;
  if (with_noise_image && (noise.pixels.nx() != out.nx || noise.pixels.ny() != out.ny))
    core::fail(core::ErrorCode::kInvalidArgument,
               req.noise_image_path + ": the noise image is " + std::to_string(noise.pixels.nx()) + "x" +
                   std::to_string(noise.pixels.ny()) + " but the image is " + std::to_string(out.nx) + "x" +
                   std::to_string(out.ny));
  // Masking (masking.h): the effective mask, the image zeroed there, the variance plane's median.
  PreparedMask masked = prepare_mask(req.masking, image.pixels, req.max_pixels, image_nonfinite);
  if (with_noise_image && masked.summary.counts.masked > 0) mask::zero_masked(noise.pixels, masked.mask);
  config::ObservationSettings observation = req.settings.observation;
  if (!req.masking.variance_path.empty()) {
    if (observation.noise_variance)
      core::fail(core::ErrorCode::kInvalidArgument,
                 "a variance plane and a configured noise variance (--noise-variance or observation.noise_variance) "
                 "were both given: drop one");
    std::string sha = req.masking.variance_sha256;  // an upload's verified digest, else from the read
    masked.summary.variance_median = variance_plane_median(req.masking, masked.mask, req.max_pixels,
                                                           &masked.summary.variance_hdu, sha.empty() ? &sha : nullptr);
    masked.summary.variance_sha256 = sha;
    observation.noise_variance = masked.summary.variance_median;
  }
  out.masking = masked.summary;
  out.wcs = resolve_image_wcs(image.header, out.nx, out.ny, req.image_path, req.wcs);
  out.observation = resolve_observation(observation, image.header, image.pixels, req.image_path,
                                        masked.summary.counts.masked > 0 ? &masked.mask : nullptr, &out.wcs);
  if (masked.summary.variance_median) out.observation.noise_variance_source = "variance plane median (unmasked pixels)";
  out.warnings = out.observation.warnings;
  if (masked.summary.counts.non_finite > 0)
    out.warnings.push_back(std::to_string(masked.summary.counts.non_finite) +
                           " non-finite (NaN/Inf) image pixels are masked (set to 0, flags bit 8 near them)");
  out.read_seconds = core::seconds_since(t0);

  const auto t1 = Clock::now();
  const psf::PsfProduct psf = psf::make_psf_image(req.settings.observation.psf, req.settings.fpfs.npix,
                                                  out.observation.pixel_scale);
  out.psf_description = psf.description;
  if (psf.psf.cropped_flux_fraction > 1e-3)
    out.warnings.push_back("the PSF image loses " + std::to_string(100 * psf.psf.cropped_flux_fraction) +
                           "% of its flux when cropped to the stamp size");
  std::optional<psf::GridPsfFile> grid;
  if (has_psf_grid(req)) {
    grid.emplace(read_request_psf_grid(req));
    out.psf_grid_description = grid->model.describe();
    for (std::size_t c = 0; c < grid->plane_sums.size(); ++c)
      if (std::abs(grid->plane_sums[c] - 1.0) > 1e-3)
        out.warnings.push_back("PSF grid plane " + std::to_string(c) + " sums to " +
                               core::format_significant(grid->plane_sums[c], 8) +
                               ", not 1 (it is normalised to 1, as --psf is)");
  }
  fpfs::EstimatorOptions eo;
  eo.fpfs = req.settings.fpfs;
  eo.psf = psf.psf.image;
  eo.pixel_scale = out.observation.pixel_scale;
  eo.noise_variance = out.observation.noise_variance;
  eo.mag_zero = req.settings.observation.mag_zero;
  const fpfs::Estimator estimator(std::move(eo));
  out.estimator = estimator.summary();
  out.setup_seconds = core::seconds_since(t1);

  fpfs::Renoising renoising = fpfs::Renoising::none();
  if (req.renoise == RenoiseMode::kNoiseImage) renoising = fpfs::Renoising::image(noise.pixels);
  if (req.renoise == RenoiseMode::kSeed)
    renoising = fpfs::Renoising::seed(req.noise_seed, masked.summary.counts.masked > 0 ? &masked.mask : nullptr);
  fpfs::ProcessOptions po;
  po.threads = req.threads;
  po.stop = req.stop;
  po.progress = req.progress;
  if (grid) po.psf_model = &grid->model;
  fpfs::Result result = estimator.process(image.pixels, renoising, nullptr, po);
  if (req.progress) req.progress->begin("catalogue", 0);
  out.process = result.summary;
  if (req.wcs.shear_frame == ShearFrame::kSky) rotate_to_sky_frame(*out.wcs.wcs, result.rows, result.extra);
  out.shear = fpfs::estimate_shear(result.rows);
  if (out.process.flagged > 0)
    out.warnings.push_back(std::to_string(out.process.flagged) + " of " + std::to_string(out.process.detections) +
                           " detections have non-finite moments (pixel values near the limits of double precision?); "
                           "they are flagged (fpfs_flag = 1) with zero weight");
  if (out.process.detections == 0)
    out.warnings.push_back("no detections: the catalogue is empty (a valid table with no rows)");
  else if (!out.shear.usable())
    out.warnings.push_back("no usable detections (no row with fpfs_w > 0): the catalogue has no shear information");
  out.catalogue = fpfs::make_table(result.rows, result.extra);
  // ra, dec (and the sky shear frame), then id, flags, mask_fraction: after AnaCal's columns and
  // anacald's fpfs_* additions.
  add_sky_columns(out.catalogue, result.rows, out.wcs, req.wcs.shear_frame);
  add_source_columns(out.catalogue, result.rows, masked, req.settings.fpfs.npix, req.settings.fpfs.sigma_shapelets,
                     out.observation.pixel_scale);
  add_provenance(out.catalogue.header(), req, out, image_sha, noise_sha, psf.sha256);
  add_mask_provenance(out.catalogue.header(), req.masking, out.masking);
  if (grid) {
    // After every other column (AnaCal's, then anacald's): only with a grid, so catalogues
    // measured with one constant PSF keep their columns.
    std::vector<std::int32_t> cells(result.psf_cells.begin(), result.psf_cells.end());
    out.catalogue.add("psf_cell", std::move(cells), "",
                      "PSF grid plane used to measure the source (iy * PSFGNX + ix at its detection pixel)");
    add_psf_grid_provenance(out.catalogue.header(), *grid);
  }
  out.total_seconds = core::seconds_since(t0);
  return out;
}

MemoryEstimate estimate_measure_memory(std::int64_t nx, std::int64_t ny, RenoiseMode renoise, int threads,
                                       std::int64_t psf_grid_cells, int npix, bool mask_plane, bool variance_plane) {
  MemoryEstimate m;
  m.nx = nx;
  m.ny = ny;
  const std::int64_t pixels = nx * ny;
  m.image = 8 * pixels;
  m.noise = renoise == RenoiseMode::kNone ? 0 : 8 * pixels;
  constexpr std::int64_t kPatchPixels = std::int64_t{fpfs::PatchGrid::kPatch} * fpfs::PatchGrid::kPatch;
  m.workspaces = std::max(1, core::resolve_threads(threads)) * (8 + 2 * 16) * kPatchPixels;  // real + 2 half spectra
  // The single-pass reads (io::read_image): per file being read, 1 MiB being decoded, one being
  // hashed and two queued for the hashing thread; the image and the noise image are read together.
  m.workspaces += (renoise == RenoiseMode::kNoiseImage ? 2 : 1) * 4 * (std::int64_t{1} << 20);
  const std::int64_t rows = pixels / 256 + 1;
  m.catalogue = rows * 2 * static_cast<std::int64_t>(sizeof(fpfs::FpfsRow));
  // The effective mask always (NaN/Inf pixels); a mask plane is read as float64 and freed before
  // a variance plane is read as float64 and its unmasked values copied for the median.
  m.mask = pixels + (variance_plane ? 16 * pixels : mask_plane ? 8 * pixels : 0);
  // The cube as read and as held by the model, and per cell the image and noise factors of up to
  // three kernels at no more than the npix (npix/2 + 1) half-plane points (16 bytes each).
  const std::int64_t plane = std::int64_t{npix} * npix;
  m.psf_grid = psf_grid_cells * (2 * 8 * plane + 3 * 2 * 16 * (std::int64_t{npix} * (npix / 2 + 1)));
  return m;
}

MemoryEstimate estimate_measure_memory(const MeasureRequest& req) {
  check_fits_input(req.image_path, "image");  // a regular file (a FIFO would block the read), not truncated
  if (req.renoise == RenoiseMode::kNoiseImage) check_fits_input(req.noise_image_path, "noise image");
  if (req.settings.observation.psf.model == "image") check_fits_input(req.settings.observation.psf.file, "PSF");
  const io::ImageShape shape = io::read_image_shape(req.image_path, req.hdu);
  if (req.max_pixels >= 0 && shape.nx > req.max_pixels / std::max<std::int64_t>(shape.ny, 1))
    core::fail(core::ErrorCode::kResourceExhausted,
               req.image_path + ": image " + std::to_string(shape.nx) + "x" + std::to_string(shape.ny) +
                   " has more pixels than the limit of " + std::to_string(req.max_pixels));
  for (const auto& [path, hdu, what] : {std::tuple{req.masking.mask_path, req.masking.mask_hdu, "mask"},
                                        std::tuple{req.masking.variance_path, req.masking.variance_hdu, "variance plane"}}) {
    if (path.empty()) continue;
    check_fits_input(path, what);
    const io::ImageShape plane = io::read_image_shape(path, hdu);
    if (plane.nx != shape.nx || plane.ny != shape.ny)
      core::fail(core::ErrorCode::kInvalidArgument, path + ": the " + std::string(what) + " is " + std::to_string(plane.nx) + "x" +
                                                        std::to_string(plane.ny) + " but the image is " +
                                                        std::to_string(shape.nx) + "x" + std::to_string(shape.ny));
  }
  std::int64_t cells = 0;
  if (has_psf_grid(req)) cells = read_request_psf_grid(req).model.layout().num_cells();
  return estimate_measure_memory(shape.nx, shape.ny, req.renoise, req.threads, cells, req.settings.fpfs.npix,
                                 !req.masking.mask_path.empty(), !req.masking.variance_path.empty());
}

std::string describe(const MemoryEstimate& m) {
  auto mb = [](std::int64_t b) {
    std::ostringstream s;
    s << std::fixed << std::setprecision(1) << static_cast<double>(b) / 1e6;
    return s.str();
  };
  return mb(m.total()) + " MB (image " + mb(m.image) + ", noise " + mb(m.noise) + ", workspaces " + mb(m.workspaces) +
         ", catalogue " + mb(m.catalogue) + ", mask " + mb(m.mask) +
         (m.psf_grid > 0 ? ", PSF grid " + mb(m.psf_grid) : std::string()) + ")";
}

}  // namespace anacal::pipeline
