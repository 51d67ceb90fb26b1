#pragma once
// What a measurement takes from the image's celestial WCS (docs/design/wcs.md): the checks that make
// the WCS's pixel scale usable by the estimator, the catalogue's ra/dec columns and header cards,
// and the optional rotation of the shapes to the sky frame. measure_image() is the one caller.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "anacal/fpfs/catalogue.h"
#include "anacal/io/table.h"
#include "anacal/wcs/wcs.h"

namespace anacal::pipeline {

enum class ShearFrame {
  kPixel,  // AnaCal's: e1 > 0 along x, e2 > 0 along x = y (default)
  kSky,    // the local (east, north) frame: e1 > 0 east-west, e2 > 0 north-east/south-west
};
ShearFrame parse_shear_frame(const std::string& text);  // "pixel" | "sky"; kInvalidArgument otherwise
std::string to_string(ShearFrame frame);

struct WcsOptions {
  bool ignore = false;  // --ignore-wcs: PIXSCALE / --pixel-scale only, ra/dec NaN, no checks
  ShearFrame shear_frame = ShearFrame::kPixel;
};

// The documented tolerances (docs/cli.md, --help): the local pixel scale at the four corner pixels
// may differ from the centre's by 1 %; the pixel must be square to 1e-3 at the centre; an explicit
// --pixel-scale or a header PIXSCALE must agree with the WCS's to 1e-3 (relative).
inline constexpr double kPixelScaleVariationTolerance = 0.01;
inline constexpr double kPixelAnisotropyTolerance = 1e-3;
inline constexpr double kPixelScaleAgreementTolerance = 1e-3;

// The image's celestial WCS as the measurement uses it.
struct ImageWcs {
  std::shared_ptr<const wcs::Wcs> wcs;  // null: no celestial WCS, or ignored
  std::string status;                   // "image header", "none", "ignored (--ignore-wcs)"
  wcs::LocalFrame centre;               // at ((nx-1)/2, (ny-1)/2), when wcs is set
  double max_scale_variation = 0;       // max |s_corner / s_centre - 1|
};

// Parses and checks the WCS of an nx x ny image (kInvalidArgument naming `image_name` and the
// numbers): non-equatorial axes or an FK4/apparent frame, a scale that varies more than the
// tolerance, non-square pixels, corners whose sky position does not map back to the pixel. With
// options.ignore, or without celestial axes, the result has no wcs.
ImageWcs resolve_image_wcs(const io::Header& header, std::int64_t nx, std::int64_t ny, const std::string& image_name,
                           const WcsOptions& options);

// Rotates every spin-2 shape and its responses, of the rows and the extra kernels, from the pixel
// frame to the local sky frame at each row's (x, y) (wcs::ShearRotation).
void rotate_to_sky_frame(const wcs::Wcs& wcs, std::vector<fpfs::FpfsRow>& rows, std::vector<fpfs::ExtraShapes>& extra);

// Appends ra, dec (float64 deg, ICRS) from the WCS at each row's x, y (NaN without a WCS) and writes
// the WCS cards: the celestial cards the image had, WCSUSED, the centre's position angle, parity and
// scale, and the shear frame with its convention.
void add_sky_columns(io::Table& table, const std::vector<fpfs::FpfsRow>& rows, const ImageWcs& image_wcs,
                     ShearFrame frame);

}  // namespace anacal::pipeline
