#include "anacal/pipeline/sky_frame.h"

#include <cmath>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"

namespace anacal::pipeline {
namespace {

using core::ErrorCode;

std::string num(double v) { return core::format_significant(v, 6); }

void rotate_shape(const wcs::ShearRotation& r, fpfs::FpfsShape& s) {
  r.apply(s.e1, s.e2);
  r.apply(s.q1, s.q2);
  r.apply(s.m22c, s.m22s);
  r.apply_diagonal(s.de1_dg1, s.de2_dg2);
  r.apply_diagonal(s.dq1_dg1, s.dq2_dg2);
  r.apply_diagonal(s.dm22c_dg1, s.dm22s_dg2);
  r.apply(s.dm00_dg1, s.dm00_dg2);
  r.apply(s.dm20_dg1, s.dm20_dg2);
}

}  // namespace

ShearFrame parse_shear_frame(const std::string& text) {
  if (text == "pixel") return ShearFrame::kPixel;
  if (text == "sky") return ShearFrame::kSky;
  core::fail(ErrorCode::kInvalidArgument, "shear frame '" + text + "': expected pixel or sky");
}

std::string to_string(ShearFrame frame) { return frame == ShearFrame::kSky ? "sky" : "pixel"; }

ImageWcs resolve_image_wcs(const io::Header& header, std::int64_t nx, std::int64_t ny, const std::string& image_name,
                           const WcsOptions& options) {
  ImageWcs out;
  if (options.ignore) {
    out.status = "ignored (--ignore-wcs)";
    if (options.shear_frame == ShearFrame::kSky)
      core::fail(ErrorCode::kInvalidArgument, image_name + ": --shear-frame sky needs the image's WCS; drop --ignore-wcs");
    return out;
  }
  std::optional<wcs::Wcs> parsed = wcs::Wcs::from_header(header, image_name);
  if (!parsed) {
    out.status = "none";
    if (options.shear_frame == ShearFrame::kSky)
      core::fail(ErrorCode::kInvalidArgument, image_name +
                                                  ": --shear-frame sky needs a celestial WCS (CTYPE1/2 RA---xxx/DEC--xxx), "
                                                  "and the header has none");
    return out;
  }
  const wcs::Wcs& w = *parsed;
  if (!w.equatorial())
    core::fail(ErrorCode::kInvalidArgument, image_name + ": the WCS axes are " + w.ctype_longitude() + "/" +
                                                w.ctype_latitude() +
                                                ", not RA/DEC: ra, dec would not be equatorial; give --ignore-wcs to measure in pixels");
  const std::string frame = w.radesys();
  if (!(frame.empty() || frame == "ICRS" || frame == "FK5"))
    core::fail(ErrorCode::kInvalidArgument, image_name + ": the WCS frame RADESYS = '" + frame +
                                                "' is not ICRS or FK5; give --ignore-wcs to measure in pixels");
  const wcs::PixelPosition centre{0.5 * static_cast<double>(nx - 1), 0.5 * static_cast<double>(ny - 1)};
  out.centre = w.local_frame(centre);
  if (out.centre.anisotropy > kPixelAnisotropyTolerance)
    core::fail(ErrorCode::kInvalidArgument,
               image_name + ": the WCS pixels are not square at the image centre (singular values differ by " +
                   num(100 * out.centre.anisotropy) + " %, tolerance " + num(100 * kPixelAnisotropyTolerance) +
                   " %); the estimator needs square pixels (--ignore-wcs measures with PIXSCALE or --pixel-scale)");
  const wcs::PixelPosition corners[4] = {{0, 0},
                                         {static_cast<double>(nx - 1), 0},
                                         {0, static_cast<double>(ny - 1)},
                                         {static_cast<double>(nx - 1), static_cast<double>(ny - 1)}};
  for (const wcs::PixelPosition& c : corners) {
    const double s = w.local_frame(c).pixel_scale;
    const double variation = std::fabs(s / out.centre.pixel_scale - 1.0);
    if (variation > kPixelScaleVariationTolerance)
      core::fail(ErrorCode::kInvalidArgument,
                 image_name + ": the WCS pixel scale varies across the image: " + num(s) + " arcsec at pixel (" +
                     num(c.x) + ", " + num(c.y) + ") vs " + num(out.centre.pixel_scale) + " at the centre (" +
                     num(100 * variation) + " %, tolerance " + num(100 * kPixelScaleVariationTolerance) +
                     " %); measure smaller cut-outs, or give --ignore-wcs");
    out.max_scale_variation = std::max(out.max_scale_variation, variation);
  }
  for (const wcs::PixelPosition& c : {centre, corners[0], corners[1], corners[2], corners[3]}) {
    wcs::PixelPosition back{};
    try {
      back = w.sky_to_pixel(w.pixel_to_sky(c));
    } catch (const core::Error& e) {
      core::fail(ErrorCode::kInvalidArgument, std::string(e.what()) + " (the WCS cannot be inverted over the image)");
    }
    if (std::hypot(back.x - c.x, back.y - c.y) > 1e-3)
      core::fail(ErrorCode::kInvalidArgument, image_name + ": the WCS cannot be inverted: pixel (" + num(c.x) + ", " +
                                                  num(c.y) + ") maps back to (" + num(back.x) + ", " + num(back.y) + ")");
  }
  out.status = "image header";
  out.wcs = std::make_shared<const wcs::Wcs>(std::move(*parsed));
  return out;
}

void rotate_to_sky_frame(const wcs::Wcs& w, std::vector<fpfs::FpfsRow>& rows, std::vector<fpfs::ExtraShapes>& extra) {
  for (std::size_t k = 0; k < rows.size(); ++k) {
    fpfs::FpfsRow& r = rows[k];
    const wcs::ShearRotation rot = wcs::shear_rotation(w.local_frame({r.x, r.y}));
    rot.apply(r.e1, r.e2);
    rot.apply(r.q1, r.q2);
    rot.apply_diagonal(r.de1_dg1, r.de2_dg2);
    rot.apply_diagonal(r.dq1_dg1, r.dq2_dg2);
    rot.apply(r.dw_dg1, r.dw_dg2);
    rot.apply(r.dm00_dg1, r.dm00_dg2);
    rot.apply(r.dm20_dg1, r.dm20_dg2);
    for (fpfs::ExtraShapes& e : extra)
      if (k < e.shapes.size()) rotate_shape(rot, e.shapes[k]);
  }
}

void add_sky_columns(io::Table& table, const std::vector<fpfs::FpfsRow>& rows, const ImageWcs& image_wcs,
                     ShearFrame frame) {
  std::vector<double> ra(rows.size(), std::nan("")), dec(rows.size(), std::nan(""));
  if (image_wcs.wcs) {
    std::vector<wcs::PixelPosition> pix(rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) pix[k] = {rows[k].x, rows[k].y};
    const std::vector<wcs::SkyPosition> sky = image_wcs.wcs->pixel_to_sky_or_nan(pix);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      ra[k] = sky[k].ra;
      dec[k] = sky[k].dec;
    }
  }
  const std::string how = image_wcs.wcs ? "from the image WCS at x, y" : "NaN: no celestial WCS (WCSUSED)";
  table.add("ra", std::move(ra), "deg", "right ascension, ICRS, " + how);
  table.add("dec", std::move(dec), "deg", "declination, ICRS, " + how);

  io::Header& h = table.header();
  h.set("WCSUSED", image_wcs.status, "celestial WCS of the image: image header, none, ignored");
  if (image_wcs.wcs) {
    for (const io::HeaderCard& c : image_wcs.wcs->cards().cards()) h.set(c.key, c.value, c.comment);
    h.set("SKYFRAME", "ICRS", "ra, dec frame (RADESYS FK5 J2000 taken as ICRS)");
    h.set("WCSPA", image_wcs.centre.position_angle, "[deg] pixel +y axis east of north, image centre");
    h.set("WCSPARIT", image_wcs.centre.parity, "+1: east left of north (sky view), -1: mirrored");
    h.set("WCSSCALE", image_wcs.centre.pixel_scale, "[arcsec] WCS pixel scale sqrt|det J|, centre");
    h.set("WCSSVAR", image_wcs.max_scale_variation, "max |scale(corner)/scale(centre) - 1|");
  } else {
    h.set("SKYFRAME", "none", "ra, dec are NaN: the image has no celestial WCS");
  }
  h.set("SHFRAME", to_string(frame), "frame of e1, e2 and their responses: pixel or sky");
  if (frame == ShearFrame::kSky)
    h.set("SHFRMDEF", "e1>0 east-west, e2>0 NE-SW, local (east, north)", "sky shear frame");
  else
    h.set("SHFRMDEF", "e1>0 along x, e2>0 along x=y (AnaCal)", "pixel shear frame");
}

}  // namespace anacal::pipeline
