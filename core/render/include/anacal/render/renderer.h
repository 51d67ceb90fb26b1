#pragma once
// Drawing galaxies convolved with the PSF exactly as GalSim 2.8.4's drawImage does
// (docs/design/simulation.md §4.2), fast: the PSF (times the pixel's sinc for 'auto') is tabulated once per
// FFT size and reused for every galaxy; galaxies are evaluated row by row; FFT plans come from
// core::Fft2D. k-space is double precision whatever the output type.
//
// Per galaxy at (x, y) (0-based pixels, pixel centres on integers):
//   * the profile drawn is Convolve(Transform(galaxy (x) PSF, 1/scale, shift), Pixel(1)), the
//     pixel only for 'auto';
//   * 'auto' stamp (GalSim's drawImage(center=...) without an image): N = even
//     ceil(2 pi / stepk) of that profile (pixel units), centre pixel (ceil x, ceil y), shift
//     (x - ceil x, y - ceil y) in (-1, 0]; the stamp covers [ceil x - N/2, ceil x + N/2 - 1];
//   * 'full': the whole image is the stamp (GalSim's drawImage(image, center=(x, y))): centre
//     pixel (nx/2, ny/2), shift (x - nx/2, y - ny/2);
//   * FFT size good_fft_size(max(N_good, 2 max|bounds|, nx, ny)), at least minimum_fft_size; the
//     k grid is extended and folded when it does not reach maxk (never for PSF maxk < pi/pixel).
// The centroid lands exactly on (x, y).
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "anacal/core/image.h"
#include "anacal/psf/draw.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/profiles.h"

namespace anacal::render {

// How the FFT size of an automatic stamp is chosen (docs/design/simulation.md §4.4).
enum class FftRule {
  kGalSim,   // GalSim's: good_fft_size(stamp), at least minimum_fft_size (128): bit-exact default
  kCompact,  // opt-in: the smallest fast size >= the stamp whose estimated folding (aliasing)
             // error is below compact_tolerance x the stamp's peak; GalSim's size when none is
};

struct RenderSettings {
  double pixel_scale = 0.2;                      // arcsec / pixel
  psf::DrawMethod method = psf::DrawMethod::kAuto;  // kAuto: with the pixel; kNoPixel: without
  FftRule fft_rule = FftRule::kGalSim;
  double compact_tolerance = 1e-5;               // kCompact: folding error / stamp peak
};

// "galsim" / "compact" (the CLI's and the FITS card's spelling).
const char* fft_rule_name(FftRule rule);
FftRule parse_fft_rule(const std::string& name);  // kInvalidArgument naming the accepted values

// A drawn stamp: image pixel (i, j) is field pixel (x0 + i, y0 + j).
struct Stamp {
  std::int64_t x0 = 0, y0 = 0;
  core::ImageD image;
  int fft_size = 0;
};

// How one galaxy is drawn (exposed for tests and logs).
struct StampLayout {
  int nx = 0, ny = 0;          // stamp size
  int ix = 0, iy = 0;          // the integer centre pixel inside the stamp (GalSim's image.center)
  double sx = 0, sy = 0;       // profile centre minus that pixel (pixels)
  std::int64_t x0 = 0, y0 = 0;  // stamp origin in the field
  int good_size = 0;           // GalSim's getGoodImageSize of the shifted, pixel-convolved profile
  int fft_size = 0;            // N of the N x N FFT
  int k_size = 0;              // k grid before folding (== fft_size unless maxk > Nyquist)
};

class Renderer {
 public:
  // An analytic PSF (Moffat, Gaussian, or any profile), rendered exactly as GalSim would.
  Renderer(std::shared_ptr<const psf::Profile> psf, RenderSettings settings = {});

  // A PSF given as an image that already contains the pixel response (like psf.fits), centred on
  // pixel index (nx/2, ny/2), normalised here to unit sum. Documented approximation, not GalSim:
  // the galaxy is multiplied in k by the image's DFT instead of an interpolated PSF, i.e. the
  // galaxy's band-limited samples are convolved discretely with the PSF pixels; the method must
  // be kAuto (the image has the pixel in it) and nothing is added for the pixel. stepk of the PSF
  // is pi / (radius enclosing 1 - folding_threshold of its |flux| + half a pixel); maxk = pi/scale.
  static Renderer with_psf_image(const core::ImageD& psf_image, RenderSettings settings = {},
                                 const GSParams& gsparams = {});

  const RenderSettings& settings() const { return settings_; }
  const GSParams& gsparams() const { return gsparams_; }
  std::string psf_description() const;
  // stepk and maxk of the PSF (rad/arcsec), as used for stamp sizes and folding.
  double psf_stepk() const;
  double psf_maxk() const;

  StampLayout auto_layout(const KProfile& galaxy, double x, double y) const;
  StampLayout full_layout(const KProfile& galaxy, double x, double y, int nx, int ny) const;

  // GalSim's automatic stamp of `galaxy` centred at (x, y), on the FFT size settings().fft_rule
  // gives (stamp.fft_size says which). Thread-safe.
  Stamp draw_stamp(const KProfile& galaxy, double x, double y) const;
  // The automatic stamp of `layout` (from auto_layout) into out[0 .. nx*ny), every pixel
  // overwritten (row-major, stride nx); returns the FFT size used. draw_stamp without the image.
  int draw_auto_into(const KProfile& galaxy, const StampLayout& layout, double* out) const;

  // For tests and diagnostics of kCompact: the automatic stamp forced onto an n x n FFT (n even,
  // at least the stamp), and the estimated largest folding error (flux per pixel) of that grid
  // (infinite when there is no analytic-x PSF or galaxy to estimate it from).
  Stamp draw_stamp_on(const KProfile& galaxy, double x, double y, int n) const;
  double folding_estimate(const KProfile& galaxy, const StampLayout& layout, int n) const;

  // `galaxy` centred at (x, y) drawn over the whole of `image`, replacing or adding to its
  // pixels. Thread-safe for distinct images.
  void draw_full(const KProfile& galaxy, double x, double y, core::ImageD& image, bool add = false) const;

 private:
  struct PsfSource;
  struct Cache;
  struct KTable;
  std::shared_ptr<const KTable> psf_table(int n, int nk) const;
  Renderer(std::shared_ptr<const PsfSource> psf, RenderSettings settings, const GSParams& gsparams);
  StampLayout layout(const KProfile& galaxy, int nx, int ny, int ix, int iy, double sx, double sy) const;
  void draw(const KProfile& galaxy, const StampLayout& layout, double* out, std::int64_t out_stride, bool add) const;
  // kCompact: draws the stamp into `out` on the smallest accepted compact size and returns it; 0
  // when none is smaller than GalSim's (the caller then draws the GalSim way).
  int draw_compact(const KProfile& galaxy, const StampLayout& layout, double* out) const;
  struct CoarseK {
    double centre = 0;  // the stamp's centre pixel, roughly (flux per pixel)
    double edge = 0;    // integral of |F| along the Nyquist edges
  };
 public:
  CoarseK coarse_k(const KProfile& galaxy, const StampLayout& layout) const;
  // Stops early (returning a value >= give_up) once the estimate reaches give_up.
  double folding_estimate(const KProfile& galaxy, const StampLayout& layout, int n, double edge,
                          double give_up = std::numeric_limits<double>::infinity()) const;

  std::shared_ptr<const PsfSource> psf_;
  RenderSettings settings_;
  GSParams gsparams_;
  std::shared_ptr<Cache> cache_;  // PSF (x pixel) k tables per FFT size, shared by copies
};

// Adds the part of `stamp` that overlaps `field` (clipped at the edges).
void add_stamp(core::ImageD& field, const Stamp& stamp);

enum class StampMode { kAuto, kFull };

struct CatalogRenderStats {
  std::size_t drawn = 0;           // galaxies whose light reached the field
  std::size_t outside = 0;         // auto stamps entirely outside the field
  std::size_t no_flux = 0;         // rows with every flux 0
};

// Renders every galaxy into `field` (added to what is there). Galaxies are drawn by `threads`
// workers (0 = all available CPUs) in blocks and added in catalogue order, so the result does not
// depend on the thread count. The specs must be valid (validate()).
CatalogRenderStats render_catalog(const std::vector<GalaxySpec>& galaxies, const Renderer& renderer, StampMode mode,
                                  core::ImageD& field, int threads = 0);

}  // namespace anacal::render
