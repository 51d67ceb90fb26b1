#pragma once
// Masked pixels the way AnaCal's anacal.mask module defines them (tests/data/reference/fpfs/
// MASKS_AND_PSF.md §2-3; AnaCal <= 0.6.0's FPFS applied it, 0.7.1 ignores mask_array and
// star_catalog): the effective mask is (pixel mask AND mask bits) OR the bright-star discs OR the
// non-finite image pixels, and masked pixels are set to 0 in the image and in the renoising noise
// before detection and measurement.
//
// A MaskImage holds one byte per pixel, [y][x] like the image; each bit says why the pixel is
// masked (a pixel may carry several), 0 = good.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "anacal/core/image.h"
#include "anacal/io/header.h"

namespace anacal::mask {

using MaskImage = core::Image<std::uint8_t>;

inline constexpr std::uint8_t kPixelMask = 1;  // the pixel mask plane (AND the mask bits)
inline constexpr std::uint8_t kStarDisc = 2;   // inside a bright-star disc
inline constexpr std::uint8_t kNonFinite = 4;  // the image pixel was NaN or Inf

// AnaCal's BrightStar record: centre and radius in pixels (0-based, x = column).
struct BrightStar {
  double x = 0, y = 0, r = 0;
};

// The integer disc a star masks, after AnaCal's rounding.
struct StarDisc {
  std::int64_t xc = 0, yc = 0;  // centre pixel, may lie off the image
  std::int64_t radius = 0;      // R >= 1
};

// AnaCal's add_bright_star_mask (include/anacal/mask.h): centre xc = int(x + 0.5), yc = int(y +
// 0.5) (a C++ int cast: truncation toward zero), R = round(r) (half away from zero), at least 1;
// stars with a non-finite or negative r (or a non-finite centre) are skipped; pixel (i, j) is
// masked when (i - xc)^2 + (j - yc)^2 < R^2, clipped to the image. ORs `bit` into `mask` and returns
// the discs used (in catalogue order, skipped stars left out).
std::vector<StarDisc> add_star_discs(MaskImage& mask, const std::vector<BrightStar>& stars,
                                     std::uint8_t bit = kStarDisc);

// Which values of a mask plane mask a pixel: nullopt = any nonzero value (AnaCal: > 0 of an int16
// mask; here any nonzero, so negative int16 bit patterns count too), else value AND bits != 0.
using MaskBits = std::optional<std::uint64_t>;

// "" -> any nonzero; a number (decimal or 0x hex, > 0); or a comma-separated list of mask-plane
// names (BAD,SAT,CR) resolved through the plane's MP_<NAME> header cards (LSST/HSC: the bit
// number of each plane). kInvalidArgument naming the problem (and the planes the header defines).
MaskBits parse_mask_bits(const std::string& text, const io::Header& mask_header);
// The LSST/HSC planes that mark unusable pixels: BAD, SAT, INTRP, CR, EDGE, SUSPECT, NO_DATA (and
// BRIGHT_OBJECT, STREAK, UNMASKEDNAN when the header defines them), from the MP_* cards; without
// any MP_* card the LSST science pipelines' default bit numbers (BAD 0, SAT 1, INTRP 2, CR 3, EDGE
// 4, SUSPECT 7, NO_DATA 8). DETECTED and DETECTED_NEGATIVE are never included: they mark sources.
MaskBits lsst_mask_bits(const io::Header& mask_header);
std::string describe(const MaskBits& bits);  // "nonzero" or "0x1df"

// ORs kPixelMask into `mask` where `plane` masks the pixel (see MaskBits); returns how many pixels
// of the plane mask. kInvalidArgument (naming `name`) for a plane of another shape, non-finite
// values, or with bits, values that are not integers.
std::int64_t add_pixel_mask(MaskImage& mask, const core::ImageD& plane, const MaskBits& bits,
                            const std::string& name);

// ORs kNonFinite into `mask` where `image` is NaN or Inf and sets those pixels to 0; returns the count.
std::int64_t mask_nonfinite(MaskImage& mask, core::ImageD& image);

// Sets `image` to 0 wherever `mask` is nonzero (anacal.mask.mask_galaxy_image: zeroed, not
// interpolated). The shapes must agree (kInvalidArgument).
void zero_masked(core::ImageD& image, const MaskImage& mask);

struct MaskCounts {
  std::int64_t pixels = 0;      // image pixels
  std::int64_t masked = 0;      // any bit
  std::int64_t pixel_mask = 0;  // kPixelMask
  std::int64_t star_disc = 0;   // kStarDisc
  std::int64_t non_finite = 0;  // kNonFinite
  double masked_fraction() const { return pixels > 0 ? static_cast<double>(masked) / static_cast<double>(pixels) : 0; }
};
MaskCounts count(const MaskImage& mask);

// The masked fraction within a source's measurement aperture: the Gaussian-weighted fraction
//   f = sum_w G(d) [mask != 0] / sum_w G(d),   G(d) = exp(-d^2 / (2 sigma^2)),
// sigma = sigma_shapelets / pixel scale (pixels), over the square window |dx|, |dy| <= ceil(3
// sigma) about the source's nearest pixel; pixels of the window outside the image count as masked
// (they hold no data). f is in [0, 1]: 0 = nothing masked, 1 = all masked. Like anacal.mask's
// convolve_mask_gauss evaluated at the source, but normalised over the window.
class GaussianAperture {
 public:
  explicit GaussianAperture(double sigma_pixels);  // kInvalidArgument unless finite and > 0
  int half_width() const { return half_; }
  double sigma_pixels() const { return sigma_; }
  double masked_fraction(const MaskImage& mask, double x, double y, std::uint8_t bits = 0xFF) const;

 private:
  double sigma_ = 0;
  int half_ = 0;
  std::vector<double> weights_;  // (2 half + 1)^2, row-major
  double total_ = 0;
};

// A star catalogue: a FITS binary table with columns x, y, r (pixels, AnaCal's BrightStar; names
// matched case-insensitively, other columns ignored) in the HDU named STARS, else the first table
// that has them; or a text file whose first line that is not a # comment names x, y, r: CSV, or
// whitespace-separated when that line has no comma (ECSV's default; its # YAML header is skipped). kInvalidArgument for a file
// without those columns (naming what it has) or a row with a non-finite x or y.
std::vector<BrightStar> read_star_catalog(const std::string& path);

}  // namespace anacal::mask
