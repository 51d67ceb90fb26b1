#pragma once
// One simulated field end to end, shared by `anacal-cli simulate cluster|constant-shear --local`
// and the anacald SimulationService: the lensing model, the Moffat PSF and renderer, core/sim's
// simulate_field, the header cards (field, PSF, GSParams, lens), the truth table and the PSF image.
// simulate_field() computes, write_simulation() writes the FITS files (atomically), so the CLI
// and the server produce the same bytes apart from DATE and CHECKSUM/DATASUM.
#include <cstdint>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "anacal/core/image.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/header.h"
#include "anacal/io/table.h"

namespace anacal::pipeline {

enum class SimulationKind { kCluster, kConstantShear };

// The default sky position of simulated images (deg): the COSMOS field's centre, roughly.
inline constexpr double kDefaultSimulationRa = 150.1, kDefaultSimulationDec = 2.2;

// The TAN WCS cards of an nx x ny image centred on (ra, dec) deg: CRPIX at the image centre
// ((n-1)/2 0-based), CD matrix from the pixel scale, north up, east left, RADESYS ICRS.
void add_tan_wcs(io::Header& header, std::int64_t nx, std::int64_t ny, double pixel_scale, double ra, double dec);

// Plain values with the CLI's defaults; names follow the CLI options.
struct SimulationRequest {
  SimulationKind kind = SimulationKind::kCluster;
  // The field.
  std::int64_t size = 5000;                // 64 ... 20000 pixels a side
  std::uint64_t seed = 0;
  int rotation = 0;                        // 0, or 1 for the 90-degree twin
  std::string twin = "scene";              // scene or shape (sim::TwinKind): what rotation 1 turns
  int shear_sign = 1;                      // 1, or -1: (kappa, -gamma) at the +1 image positions
  std::string layout = "random";           // random, random_disk, grid, hex
  std::string population = "catsim";       // catsim, fixed, catalog
  std::string catalog_path;                // population "catalog": CatSim-format FITS table
  std::string fixed_morphology = "exp";    // exp, dev, bd
  double fixed_hlr = 0.5, fixed_mag = 17.0;
  double density = 0;                      // per arcmin^2; 0 = the layout default (238.3)
  double spacing = 12.0;                   // arcsec, grid/hex
  bool pixel_centres = false;
  double pixel_scale = 0.2, psf_fwhm = 0.8, psf_beta = 2.5;
  // The TAN WCS every simulated image carries: the image centre ((size-1)/2, 0-based) at this sky
  // position (deg, ICRS), north up, east left (CD1_1 < 0), the pixel scale above.
  double center_ra = kDefaultSimulationRa, center_dec = kDefaultSimulationDec;
  double noise_sigma = 0.59574;            // LSST i band; 0 = noiseless
  bool noise_image = false;                // also an independent pure-noise image
  bool truth = false;                      // also the truth catalogue
  bool psf_image = false;                  // also the PSF image for measurement
  bool float64 = false;                    // float64 pixels instead of float32
  // Opt-in speed (issue 16; docs/design/simulation.md §1.4, §4.4); the defaults are every
  // existing bit.
  std::string render_fft = "galsim";       // galsim, or compact: smaller FFTs where folding < 1e-5 of the peak
  std::string noise_generator = "polar";   // polar, or boxmuller: the vectorised generator
  int threads = 0;                         // 0 = the CPUs this process may use
  std::int64_t max_pixels = 0;             // 0 = no limit; else size^2 above it is kResourceExhausted
  std::stop_token stop{};
  // Cluster.
  double mass = 1e15;                      // M200c, Msun
  double concentration = 0;                // 0 = the paper's Table value for the mass
  double z_lens = 0.25, z_source = 1.0;
  std::string lens_mode = "exact";         // exact, xlens, no-kappa, xlens-no-kappa
  double halo_x = 0, halo_y = 0;           // arcsec from the patch centre
  // Constant shear.
  double g = 0.02;
  int component = 1;                       // 1 or 2
  std::string sign = "+";                  // "+", "-" or "0"
  double kappa = 0;
};

struct SimulationResult {
  core::ImageD image;
  io::Header header;                       // every card of the image file
  std::optional<core::ImageD> noise_image;
  io::Header noise_header;
  std::optional<io::Table> truth;          // with the image header's cards
  std::optional<core::ImageD> psf_image;   // 64x64, centre 32, sum 1
  io::Header psf_header;
  io::PixelType pixel_type = io::PixelType::kFloat32;
  std::int64_t sources = 0, rendered = 0, in_field = 0;
  double lensing_seconds = 0, render_seconds = 0, noise_seconds = 0, total_seconds = 0;
};

// kInvalidArgument naming the field for a value the CLI's option checks would refuse.
void validate_simulation_request(const SimulationRequest& request);

// Validates, then simulates (kCancelled when `stop` trips).
SimulationResult simulate_field(const SimulationRequest& request);

struct SimulationPaths {
  std::string image;                       // required
  std::string noise_image, truth, psf;     // written when set and the result has that part
  bool overwrite = false;
  std::vector<std::string> all() const;    // the non-empty paths
};

// kAlreadyExists for an existing output without `overwrite`, kInvalidArgument for two outputs
// naming one file (checked before any work). The directories are not checked: anacald's jobs
// create theirs afterwards; the CLI checks them with io::check_output_path.
void check_simulation_outputs(const SimulationPaths& paths);

// Writes the files; returns the paths written. Each file is written atomically.
std::vector<std::string> write_simulation(const SimulationResult& result, const SimulationPaths& paths);

// What the CLI prints: "out.fits: 600x600, N sources, M rendered (K reach the image), T s (...)".
std::string simulation_summary_line(const SimulationRequest& request, const SimulationResult& result,
                                    const std::string& image_path);

}  // namespace anacal::pipeline
