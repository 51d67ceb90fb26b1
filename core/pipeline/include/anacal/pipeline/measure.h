#pragma once
// One measurement end to end, shared by `anacal-cli measure --local` and the anacald server:
// read the image (and noise image), resolve pixel scale and noise variance, prepare the PSF,
// run the FPFS estimator, and build the catalogue table with its provenance header.
#include <cstdint>
#include <functional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/core/progress.h"
#include "anacal/config/settings.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/table.h"
#include "anacal/pipeline/masking.h"
#include "anacal/pipeline/observation.h"
#include "anacal/pipeline/sky_frame.h"
#include "anacal/psf/grid_psf.h"

namespace anacal::pipeline {

enum class RenoiseMode { kNoiseImage, kSeed, kNone };

struct MeasureRequest {
  std::string image_path;
  io::HduSelector hdu = io::HduSelector::first_image();
  config::Settings settings;  // estimator settings and observation (PSF model or file, overrides)
  RenoiseMode renoise = RenoiseMode::kSeed;
  std::string noise_image_path;  // kNoiseImage
  // Pixel mask, mask bits, bright stars, variance plane (masking.h); NaN/Inf image pixels are
  // always masked. Masked pixels are 0 in the image and the renoising noise (given or generated).
  MaskInputs masking;
  // Optional PSF grid layout (JSON naming its FITS cube, psf/grid_psf.h): each source is measured
  // with the PSF of its cell; settings.observation.psf stays the average PSF for detection, kmax,
  // sigma0 and the thresholds. Adds the psf_cell column and the PSFG* header cards.
  std::string psf_grid_path;
  // Or the layout typed (anacald's anacal.v1 PsfGrid), used when psf_grid_path is empty and
  // psf_grid_typed.cube_path is set: the same checks, model, column and cards as the JSON file.
  struct TypedPsfGrid {
    psf::GridLayout layout;
    std::string cube_path, cube_sha256;  // cube_sha256: verified by the caller (uploads), empty = computed
    psf::GridLayoutOrigin origin;        // the client's layout file name and digest (provenance)
  } psf_grid_typed;
  // Digests the caller has already verified (anacald's uploads); empty = compute from the file.
  std::string image_sha256, noise_image_sha256;
  std::uint64_t noise_seed = 0;  // kSeed
  int threads = 0;               // 0 = the CPUs this process may use
  std::int64_t max_pixels = io::kDefaultMaxPixels;
  // The image's celestial WCS: checked and used for the pixel scale, ra/dec and the shear frame
  // unless ignored (sky_frame.h).
  WcsOptions wcs;
  std::stop_token stop{};
  // Optional: stages "read", then the estimator's ("noise generation", "detection",
  // "measurement"), then "catalogue", with item counts, for progress reports from another thread.
  core::Progress* progress = nullptr;
};

struct MeasureOutcome {
  io::Table catalogue;  // AnaCal columns, then anacald's, with the provenance header
  fpfs::ShearEstimate shear;
  fpfs::EstimatorSummary estimator;
  fpfs::ProcessSummary process;
  ResolvedObservation observation;
  ImageWcs wcs;  // what the catalogue's ra/dec and shear frame came from
  std::string psf_description;
  std::string psf_grid_description;  // "grid 3x3 (psf_grid.json)" with a PSF grid, else empty
  std::int64_t nx = 0, ny = 0;
  int hdu_index = 0;
  MaskSummary masking;  // masked pixel counts, bits, the variance plane's median
  std::vector<std::string> warnings;
  double read_seconds = 0, setup_seconds = 0, total_seconds = 0;
};

MeasureOutcome measure_image(const MeasureRequest& request);

// True when the request names a PSF grid (a layout file or a typed layout).
bool has_psf_grid(const MeasureRequest& request);
// The request's PSF grid read and checked (psf::read_grid_psf or psf::load_grid_psf).
psf::GridPsfFile read_request_psf_grid(const MeasureRequest& request);

// Peak memory of measure_image(), before reading any pixels (docs/design/service.md §4: checked against the
// server's budget, reported by dry runs). Conservative: the catalogue is sized for one detection
// per 256 pixels (the LSST-depth density is one per ~400); the libraries' own ~20 MB are left out.
struct MemoryEstimate {
  std::int64_t nx = 0, ny = 0;
  std::int64_t image = 0;       // the pixels as float64
  std::int64_t noise = 0;       // the renoising noise image, read or generated
  std::int64_t workspaces = 0;  // per-thread detection patches and measurement stamps
  std::int64_t catalogue = 0;   // rows, then the table built from them
  std::int64_t mask = 0;        // the effective mask (1 byte a pixel), a mask plane and a variance plane as read
  std::int64_t psf_grid = 0;    // a PSF grid's planes (twice: read, then held) and per-cell factors
  std::int64_t total() const { return image + noise + workspaces + catalogue + mask + psf_grid; }
};
// `psf_grid_cells` planes of npix x npix (0: no PSF grid); a mask plane and a variance plane read.
MemoryEstimate estimate_measure_memory(std::int64_t nx, std::int64_t ny, RenoiseMode renoise, int threads,
                                       std::int64_t psf_grid_cells = 0, int npix = 64, bool mask_plane = false,
                                       bool variance_plane = false);
// Reads only the selected HDU's size; kResourceExhausted beyond max_pixels, as measure_image().
MemoryEstimate estimate_measure_memory(const MeasureRequest& request);
std::string describe(const MemoryEstimate& estimate);  // "1.2 GB (image 0.5, noise 0.5, ...)"

// A FITS input checked before any read: a regular file (core::InputFile: kNotFound,
// kPermissionDenied, kInvalidArgument for FIFOs, devices, directories, over-long names) and, if it
// starts as FITS does, of a whole number of 2880-byte blocks (kDataLoss: truncated). `what` ("image", "catalogue") starts the message.
void check_fits_input(const std::string& path, const std::string& what);

// Text for a FITS header card (provenance: file names, the PSF description): bytes outside
// printable ASCII become '?', so an unusual file name never fails the catalogue's write.
std::string card_text(std::string_view text);

// The default output name: IMAGE.fits -> IMAGE_anacal.fits (or .ecsv) beside the input.
std::string default_catalogue_path(const std::string& image_path, const std::string& extension = ".fits");

}  // namespace anacal::pipeline
