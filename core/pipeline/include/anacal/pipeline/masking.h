#pragma once
// The masking step of a measurement (issue 15 item 2; anacal.mask semantics, mask/mask.h): the
// inputs (pixel mask plane, mask bits, bright-star catalogue, variance plane), the effective mask
// they make with the image's non-finite pixels, the noise variance a variance plane gives, and the
// per-source columns id, flags and mask_fraction that follow AnaCal's columns in the catalogue.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "anacal/fpfs/catalogue.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/table.h"
#include "anacal/mask/mask.h"

namespace anacal::pipeline {

// All empty: nothing is masked but the image's NaN/Inf pixels.
struct MaskInputs {
  std::string mask_path;  // a FITS image of the image's shape (may be the image file itself)
  io::HduSelector mask_hdu = io::HduSelector::first_image();
  std::string mask_bits;   // mask::parse_mask_bits text; "" = every nonzero value (or lsst_bits)
  bool lsst_bits = false;  // without mask_bits: mask::lsst_mask_bits of the mask header (--planes lsst)
  std::string variance_path;  // per-pixel variance plane (may be the image file itself)
  io::HduSelector variance_hdu = io::HduSelector::first_image();
  std::string star_catalog_path;  // mask::read_star_catalog
  // Digests the caller has already verified; empty = computed from the file.
  std::string mask_sha256, variance_sha256, star_catalog_sha256;
  bool any() const { return !mask_path.empty() || !variance_path.empty() || !star_catalog_path.empty(); }
};

// What the masking did, for the summary and the header.
struct MaskSummary {
  mask::MaskCounts counts;  // pixels masked by the plane, the stars, non-finite image pixels, any
  std::string bits = "nonzero";  // mask::describe of the bits used
  int mask_hdu = -1, variance_hdu = -1;  // -1 = none
  std::size_t stars = 0;                 // rows of the star catalogue
  std::size_t star_discs = 0;            // discs rasterised (stars with a finite r >= 0)
  std::optional<double> variance_median;  // of the variance plane over unmasked pixels
  std::string mask_sha256, variance_sha256, star_catalog_sha256;
};

// The effective mask of an image read with its non-finite pixels (those are set to 0 and marked
// mask::kNonFinite here), the pixel mask plane and the star discs. kInvalidArgument with a clear
// message for a plane of another shape, a star catalogue without x, y, r, or an image with no
// unmasked pixel left.
struct PreparedMask {
  mask::MaskImage mask;
  std::vector<mask::StarDisc> discs;
  MaskSummary summary;
};
// `known_nonfinite`: the image's NaN/Inf count when the reader counted them (io::ImageReadOptions::
// nonfinite_pixels), so that an image without any, and no plane or stars, is not scanned again;
// -1 = unknown.
PreparedMask prepare_mask(const MaskInputs& inputs, core::ImageD& image, std::int64_t max_pixels,
                          std::int64_t known_nonfinite = -1);

// The median of the variance plane over the unmasked pixels (kInvalidArgument if the plane has
// another shape, or any unmasked value is not finite and > 0: counted, the first one named).
// `sha256`: set to the plane file's SHA-256, from the same reads as its pixels.
double variance_plane_median(const MaskInputs& inputs, const mask::MaskImage& mask, std::int64_t max_pixels,
                             int* hdu_index = nullptr, std::string* sha256 = nullptr);

// Bits of the `flags` column (int32). Documented in the header (FLAGn cards) and docs/cli.md.
inline constexpr std::int32_t kFlagEdge = 1;       // the npix x npix measurement stamp crosses the image edge
inline constexpr std::int32_t kFlagMasked = 2;     // mask_fraction > 0 (a masked pixel in the aperture window)
inline constexpr std::int32_t kFlagNearStar = 4;   // within 2 R of a bright-star disc centre
inline constexpr std::int32_t kFlagNonFinite = 8;  // a NaN/Inf image pixel (zeroed) inside the measurement stamp
inline constexpr std::int32_t kFlagMoments = 16;   // fpfs_flag != 0 (non-finite moments, zero weight)

// Appends id (int64: the row index in AnaCal's order, unique and stable for a given input), flags
// and mask_fraction (mask::GaussianAperture with sigma = sigma_shapelets / pixel scale) to
// `table`, whose rows are `rows`, and the cards that define them to its header.
void add_source_columns(io::Table& table, const std::vector<fpfs::FpfsRow>& rows, const PreparedMask& prepared,
                        int npix, double sigma_shapelets_arcsec, double pixel_scale);

// Provenance of the masking inputs: file names, SHA-256, HDUs, bits, masked pixel counts.
void add_mask_provenance(io::Header& header, const MaskInputs& inputs, const MaskSummary& summary);

}  // namespace anacal::pipeline
