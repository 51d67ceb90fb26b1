#pragma once
// 2-D FITS images through CFITSIO. Every failure is a core::Error naming the file and problem:
// kNotFound (missing), kDataLoss (not FITS, truncated, corrupt), kFailedPrecondition (no image
// HDU, wrong dimensionality), kInvalidArgument (NaN/Inf pixels, with their count; bad HDU
// selector), kResourceExhausted (more pixels than the configured limit).
//
// File names are literal: CFITSIO's extended syntax ("!out.fits", "in.fits[1]", "x[compress]") is
// not interpreted, so every plain path works; choose HDUs with HduSelector. Writers never replace
// an existing file unless `overwrite` is set (a CLI may map CFITSIO's "!" prefix onto it).
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>

#include "anacal/core/image.h"
#include "anacal/core/limits.h"
#include "anacal/io/header.h"

namespace anacal::io {

// Which HDU to read. Indices are 0-based (0 = primary), as in astropy and CFITSIO's
// `file.fits[N]`; names match EXTNAME case-insensitively.
class HduSelector {
 public:
  static HduSelector first_image() { return HduSelector(); }
  static HduSelector index(int i) { return HduSelector(i); }
  static HduSelector name(std::string extname) { return HduSelector(std::move(extname)); }
  // "3" -> index 3, "SCI" -> name; empty -> first_image(). Negative numbers are an error.
  static HduSelector parse(std::string_view text);

  bool is_first_image() const { return std::holds_alternative<std::monostate>(which_); }
  const int* as_index() const { return std::get_if<int>(&which_); }
  const std::string* as_name() const { return std::get_if<std::string>(&which_); }
  std::string describe() const;  // "first image HDU", "HDU 2", "HDU 'SCI'"

 private:
  HduSelector() = default;
  explicit HduSelector(int i) : which_(i) {}
  explicit HduSelector(std::string s) : which_(std::move(s)) {}
  std::variant<std::monostate, int, std::string> which_;
};

inline constexpr std::int64_t kDefaultMaxPixels = core::kMaxPixels;

struct ImageReadOptions {
  HduSelector hdu = HduSelector::first_image();
  std::int64_t max_pixels = kDefaultMaxPixels;
  bool allow_nonfinite = false;  // NaN/Inf pixels are an error unless allowed
  // When set: the SHA-256 (hex) of the whole file, as core::sha256_file_hex gives it. For an
  // uncompressed image of BITPIX 8/16/32/-32/-64 it comes from the same reads that fill the pixels
  // (one pass over the file, hashed on a second thread); otherwise the file is hashed after the read.
  std::string* file_sha256 = nullptr;
  // When set: the number of NaN/Inf pixels (BLANK ones included), counted while converting.
  std::int64_t* nonfinite_pixels = nullptr;
  // false: always decode through CFITSIO (tests compare the two paths bit for bit).
  bool single_pass = true;
};

struct FitsImage {
  core::ImageD pixels;  // BSCALE/BZERO applied, [y][x] with NAXIS1 = x
  Header header;        // all keywords of the HDU except the structural ones
  int hdu_index = 0;    // 0-based
  std::string extname;  // empty if none
  int bitpix = 0;       // as stored: 8, 16, 32, 64, -32, -64
};

FitsImage read_image(const std::string& path, const ImageReadOptions& options = {});
Header read_header(const std::string& path, const HduSelector& hdu = HduSelector::first_image());

// The size of the selected 2-D image without reading its pixels (compressed images included).
struct ImageShape {
  std::int64_t nx = 0, ny = 0;
  int hdu_index = 0;
};
ImageShape read_image_shape(const std::string& path, const HduSelector& hdu = HduSelector::first_image());

enum class PixelType { kFloat32, kFloat64 };

struct ImageWriteOptions {
  PixelType pixel_type = PixelType::kFloat64;
  bool overwrite = false;
  std::string extname;  // written to the primary HDU when not empty
};

// Writes a single primary-HDU image (via AtomicOutput), with the standard cards, the caller's
// header cards and CHECKSUM/DATASUM. Standard keys (ORIGIN, DATE, ...) in `header` are replaced by
// current values; structural keys (BITPIX, NAXIS*, EXTNAME, ...) are kInvalidArgument.
void write_image(const std::string& path, const core::ImageD& image, const Header& header,
                 const ImageWriteOptions& options = {});

std::string cfitsio_version();  // e.g. "4.2.0"

}  // namespace anacal::io
