#include "anacal/pipeline/masking.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "anacal/core/error.h"
#include "anacal/core/input_file.h"
#include "anacal/core/number_text.h"
#include "anacal/pipeline/measure.h"

namespace anacal::pipeline {
namespace {

using core::ErrorCode;

std::string file_sha256(const std::string& path, const std::string& known, const std::string& what) {
  if (!known.empty()) return known;
  core::InputFile file(path, what);
  return core::sha256_hex(file);
}

// `sha256`: set to the file's SHA-256 from the same reads (io::read_image's single pass).
io::FitsImage read_plane(const std::string& path, const io::HduSelector& hdu, std::int64_t max_pixels,
                         const std::string& what, std::string* sha256 = nullptr) {
  check_fits_input(path, what);
  io::ImageReadOptions read;
  read.hdu = hdu;
  read.max_pixels = max_pixels;
  read.allow_nonfinite = true;  // checked where it matters (unmasked pixels)
  read.file_sha256 = sha256;
  return io::read_image(path, read);
}

std::string name_of(const std::string& path) { return card_text(std::filesystem::path(path).filename().string()); }

}  // namespace

PreparedMask prepare_mask(const MaskInputs& in, core::ImageD& image, std::int64_t max_pixels,
                          std::int64_t known_nonfinite) {
  PreparedMask p;
  p.mask = mask::MaskImage(image.nx(), image.ny(), 0);
  if (known_nonfinite != 0) mask::mask_nonfinite(p.mask, image);
  // Nothing can be masked: the counts are known without a pass over the mask and the image.
  const bool none_masked = known_nonfinite == 0 && in.mask_path.empty() && in.star_catalog_path.empty();
  if (!in.mask_path.empty()) {
    std::string sha = in.mask_sha256;  // an upload's verified digest, else from the read
    const io::FitsImage plane = read_plane(in.mask_path, in.mask_hdu, max_pixels, "mask", sha.empty() ? &sha : nullptr);
    const mask::MaskBits bits = !in.mask_bits.empty() ? mask::parse_mask_bits(in.mask_bits, plane.header)
                                : in.lsst_bits        ? mask::lsst_mask_bits(plane.header)
                                                      : mask::MaskBits{};
    p.summary.bits = mask::describe(bits);
    p.summary.mask_hdu = plane.hdu_index;
    mask::add_pixel_mask(p.mask, plane.pixels, bits, in.mask_path);
    p.summary.mask_sha256 = sha;
  } else if (!in.mask_bits.empty()) {
    core::fail(ErrorCode::kInvalidArgument, "--mask-bits selects bits of a mask plane: give --mask or --mask-hdu");
  }
  if (!in.star_catalog_path.empty()) {
    const std::vector<mask::BrightStar> stars = mask::read_star_catalog(in.star_catalog_path);
    p.summary.stars = stars.size();
    p.discs = mask::add_star_discs(p.mask, stars);
    p.summary.star_discs = p.discs.size();
    p.summary.star_catalog_sha256 = file_sha256(in.star_catalog_path, in.star_catalog_sha256, "star catalogue");
  }
  if (none_masked) {
    p.summary.counts.pixels = static_cast<std::int64_t>(p.mask.size());
  } else {
    p.summary.counts = mask::count(p.mask);
  }
  if (p.summary.counts.masked == p.summary.counts.pixels)
    core::fail(ErrorCode::kInvalidArgument,
               "every pixel of the " + std::to_string(image.nx()) + "x" + std::to_string(image.ny()) +
                   " image is masked (pixel mask " + std::to_string(p.summary.counts.pixel_mask) + ", star discs " +
                   std::to_string(p.summary.counts.star_disc) + ", non-finite " +
                   std::to_string(p.summary.counts.non_finite) + " pixels): nothing is left to measure");
  if (p.summary.counts.masked > 0) mask::zero_masked(image, p.mask);
  return p;
}

double variance_plane_median(const MaskInputs& in, const mask::MaskImage& mask, std::int64_t max_pixels, int* hdu_index,
                             std::string* sha256) {
  const io::FitsImage plane = read_plane(in.variance_path, in.variance_hdu, max_pixels, "variance plane", sha256);
  if (hdu_index) *hdu_index = plane.hdu_index;
  const core::ImageD& v = plane.pixels;
  if (v.nx() != mask.nx() || v.ny() != mask.ny())
    core::fail(ErrorCode::kInvalidArgument, in.variance_path + ": the variance plane is " + std::to_string(v.nx()) + "x" +
                                                std::to_string(v.ny()) + " but the image is " + std::to_string(mask.nx()) +
                                                "x" + std::to_string(mask.ny()));
  std::vector<double> good;
  good.reserve(v.size());
  std::int64_t bad = 0, first_x = -1, first_y = -1;
  double first = 0;
  for (std::int64_t y = 0; y < v.ny(); ++y)
    for (std::int64_t x = 0; x < v.nx(); ++x) {
      if (mask(y, x)) continue;
      const double value = v(y, x);
      if (std::isfinite(value) && value > 0) {
        good.push_back(value);
        continue;
      }
      if (bad++ == 0) {
        first_x = x;
        first_y = y;
        first = value;
      }
    }
  if (bad > 0)
    core::fail(ErrorCode::kInvalidArgument,
               in.variance_path + ": the variance plane has " + std::to_string(bad) +
                   " unmasked pixels that are not finite and > 0 (the first at x = " + std::to_string(first_x) +
                   ", y = " + std::to_string(first_y) + ": " + core::format_significant(first, 10) +
                   "); mask them or fix the plane");
  if (good.empty()) core::fail(ErrorCode::kInvalidArgument, in.variance_path + ": no unmasked pixel in the variance plane");
  const auto mid = good.begin() + static_cast<std::ptrdiff_t>(good.size() / 2);
  std::nth_element(good.begin(), mid, good.end());
  double median = *mid;
  if (good.size() % 2 == 0) median = 0.5 * (median + *std::max_element(good.begin(), mid));
  return median;
}

void add_source_columns(io::Table& table, const std::vector<fpfs::FpfsRow>& rows, const PreparedMask& prepared,
                        int npix, double sigma_shapelets_arcsec, double pixel_scale) {
  const mask::MaskImage& m = prepared.mask;
  const mask::GaussianAperture aperture(sigma_shapelets_arcsec / pixel_scale);
  const bool any_nonfinite = prepared.summary.counts.non_finite > 0;
  const bool any_masked = prepared.summary.counts.masked > 0;
  std::vector<std::int64_t> id(rows.size());
  std::vector<std::int32_t> flags(rows.size(), 0);
  std::vector<double> fraction(rows.size(), 0.0);
  const std::int64_t half = npix / 2;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const fpfs::FpfsRow& r = rows[k];
    id[k] = static_cast<std::int64_t>(k);
    // The stamp is taken about the nearest pixel (extract_stamp: [c - npix/2, c + npix/2)).
    const double xr = std::round(r.x), yr = std::round(r.y);
    const auto xi = static_cast<std::int64_t>(xr), yi = static_cast<std::int64_t>(yr);
    std::int32_t f = 0;
    if (xi - half < 0 || yi - half < 0 || xi + half > m.nx() || yi + half > m.ny()) f |= kFlagEdge;
    // Without any masked pixel the fraction is 0 inside the image; the window may still leave it.
    fraction[k] = any_masked || (f & kFlagEdge) ? aperture.masked_fraction(m, r.x, r.y) : 0.0;
    if (fraction[k] > 0) f |= kFlagMasked;
    for (const mask::StarDisc& d : prepared.discs) {
      const double dx = xr - static_cast<double>(d.xc), dy = yr - static_cast<double>(d.yc);
      const double reach = 2.0 * static_cast<double>(d.radius);
      if (dx * dx + dy * dy < reach * reach) {
        f |= kFlagNearStar;
        break;
      }
    }
    if (any_nonfinite) {
      for (std::int64_t j = std::max<std::int64_t>(0, yi - half); j < std::min(m.ny(), yi + half) && !(f & kFlagNonFinite); ++j)
        for (std::int64_t i = std::max<std::int64_t>(0, xi - half); i < std::min(m.nx(), xi + half); ++i)
          if (m(j, i) & mask::kNonFinite) {
            f |= kFlagNonFinite;
            break;
          }
    }
    if (r.flag != 0) f |= kFlagMoments;
    flags[k] = f;
  }
  table.add("id", std::move(id), "", "source id: the row index in AnaCal's order (unique, stable for a given input)");
  table.add("flags", std::move(flags), "", "bit field: 1 edge, 2 masked, 4 near a bright star, 8 non-finite pixel, 16 fpfs_flag");
  table.add("mask_fraction", std::move(fraction), "",
            "Gaussian(sigma_h)-weighted masked fraction of the aperture window, in [0, 1]");
  io::Header& h = table.header();
  h.set("FLAG1", "EDGE", "flags bit 1: the npix stamp crosses the image edge");
  h.set("FLAG2", "MASKED", "flags bit 2: mask_fraction > 0");
  h.set("FLAG4", "NEARSTAR", "flags bit 4: within 2 R of a bright-star disc centre");
  h.set("FLAG8", "NONFINIT", "flags bit 8: a NaN/Inf image pixel in the npix stamp");
  h.set("FLAG16", "MOMENTS", "flags bit 16: fpfs_flag != 0");
  h.set("MFSIGMA", aperture.sigma_pixels(), "[pix] mask_fraction Gaussian sigma (sigma_h)");
  h.set("MFHALF", aperture.half_width(), "[pix] mask_fraction window half width ceil(3 sigma)");
}

void add_mask_provenance(io::Header& h, const MaskInputs& in, const MaskSummary& s) {
  h.set("MASKMODE", "zeroed", "masked pixels set to 0 in image and noise (anacal.mask)");
  if (!in.mask_path.empty()) {
    h.set("MASK", name_of(in.mask_path), "pixel mask plane");
    h.set("MASKSHA", s.mask_sha256, "SHA-256 of the mask file");
    h.set("MASKHDU", s.mask_hdu, "HDU of the mask plane (0 = primary)");
    h.set("MASKBITS", s.bits, "mask values that mask a pixel (AND bits, or nonzero)");
  }
  if (!in.star_catalog_path.empty()) {
    h.set("STARCAT", name_of(in.star_catalog_path), "bright-star catalogue (x, y, r pixels)");
    h.set("STARSHA", s.star_catalog_sha256, "SHA-256 of the star catalogue file");
    h.set("NSTARS", static_cast<std::int64_t>(s.stars), "rows of the star catalogue");
    h.set("NSTARDSC", static_cast<std::int64_t>(s.star_discs), "star discs masked (finite r >= 0)");
  }
  if (!in.variance_path.empty()) {
    h.set("VARPLANE", name_of(in.variance_path), "variance plane");
    h.set("VARSHA", s.variance_sha256, "SHA-256 of the variance file");
    h.set("VARHDU", s.variance_hdu, "HDU of the variance plane (0 = primary)");
    if (s.variance_median) h.set("VARMED", *s.variance_median, "median variance over unmasked pixels");
  }
  h.set("NMASKPIX", s.counts.pixel_mask, "[pix] masked by the pixel mask plane");
  h.set("NSTARPIX", s.counts.star_disc, "[pix] masked by bright-star discs");
  h.set("NNANPIX", s.counts.non_finite, "[pix] non-finite image pixels (masked)");
  h.set("NMASKED", s.counts.masked, "[pix] masked in all (effective mask)");
  h.set("MASKFRAC", s.counts.masked_fraction(), "fraction of the image masked");
}

}  // namespace anacal::pipeline
