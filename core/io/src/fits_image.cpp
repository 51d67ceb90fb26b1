#include "anacal/io/fits_image.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "fits_handle.h"

namespace anacal::io {
namespace {

using core::ErrorCode;
using detail::FitsFile;
using detail::HduInfo;

bool is_2d_image(const HduInfo& h) {
  return h.type == IMAGE_HDU && h.naxis == 2 && h.naxes[0] > 0 && h.naxes[1] > 0;
}

// Positions `file` at the HDU chosen by `sel`. With `need_image`, the HDU must be a 2-D image.
HduInfo select_hdu(const FitsFile& file, const HduSelector& sel, bool need_image) {
  const std::string& path = file.path();
  std::vector<HduInfo> seen;
  std::optional<HduInfo> found = detail::find_selected_hdu(file, sel, &seen);
  if (sel.is_first_image()) {
    found = detail::find_hdu(file, [&](const HduInfo& h) { return !need_image || is_2d_image(h); }, &seen);
    if (!found)
      core::fail(ErrorCode::kFailedPrecondition,
                 path + ": no 2-D image HDU (found: " + detail::describe_all(seen) + ")");
  }
  if (need_image && !is_2d_image(*found)) {
    std::string why = found->type != IMAGE_HDU ? "is a table, not an image"
                      : found->naxis == 2      ? "is an empty image"
                                               : "is not a 2-D image (NAXIS=" + std::to_string(found->naxis) + ")";
    core::fail(ErrorCode::kFailedPrecondition, path + ": " + sel.describe() + " " + why + " [" +
                                                   found->describe() + "]");
  }
  return *found;
}

}  // namespace

HduSelector HduSelector::parse(std::string_view text) {
  const auto b = text.find_first_not_of(" \t");
  if (b == std::string_view::npos) return first_image();
  const auto e = text.find_last_not_of(" \t");
  text = text.substr(b, e - b + 1);
  const bool numeric = std::all_of(text.begin() + (text[0] == '-' || text[0] == '+' ? 1 : 0), text.end(),
                                   [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }) &&
                       text.size() > (text[0] == '-' || text[0] == '+' ? 1u : 0u);
  if (!numeric) return name(std::string(text));
  if (text[0] == '-')
    core::fail(ErrorCode::kInvalidArgument, "HDU index must not be negative: '" + std::string(text) + "'");
  if (text[0] == '+') text.remove_prefix(1);
  int value = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), value);
  if (res.ec != std::errc() || res.ptr != text.data() + text.size())
    core::fail(ErrorCode::kInvalidArgument, "HDU index out of range: '" + std::string(text) + "'");
  return index(value);
}

std::string HduSelector::describe() const {
  if (const int* i = as_index()) return "HDU " + std::to_string(*i);
  if (const std::string* n = as_name()) return "HDU '" + *n + "'";
  return "first image HDU";
}

FitsImage read_image(const std::string& path, const ImageReadOptions& options) {
  FitsFile file = FitsFile::open_read(path);
  const HduInfo info = select_hdu(file, options.hdu, /*need_image=*/true);
  fitsfile* f = file.get();
  const std::string what = "HDU " + std::to_string(info.index);

  const std::int64_t nx = info.naxes[0], ny = info.naxes[1];
  // Before allocating: nx * ny must not overflow nor exceed the limit.
  if (options.max_pixels >= 0 && (nx > options.max_pixels / ny))
    core::fail(ErrorCode::kResourceExhausted,
               path + ": image " + std::to_string(nx) + "x" + std::to_string(ny) + " in " + what + " has " +
                   std::to_string(static_cast<long double>(nx) * ny > 9e18 ? -1 : nx * ny) +
                   " pixels, more than the limit of " + std::to_string(options.max_pixels));
  int status = 0;
  int compressed = fits_is_compressed_image(f, &status);
  status = 0;
  detail::check_data_present(f, path, file.file_size(), what);
  detail::check_scaling(f, path, what);
  detail::check_compressed_image(f, path, what, /*check_streams=*/true);

  FitsImage out;
  out.hdu_index = info.index;
  out.extname = info.extname;
  out.bitpix = info.bitpix;
  out.pixels = core::ImageD(nx, ny);

  // Integer images may mark undefined pixels with BLANK; they become NaN (then counted below).
  double nan = std::numeric_limits<double>::quiet_NaN();
  const bool integer = info.bitpix > 0;
  LONGLONG first[2] = {1, 1};
  int anynul = 0;
  fits_read_pixll(f, TDOUBLE, first, static_cast<LONGLONG>(nx * ny), integer || compressed ? &nan : nullptr,
                  out.pixels.data(), &anynul, &status);
  detail::check_fits(status, ErrorCode::kDataLoss, path, "cannot read the pixels of " + what + " (truncated or corrupt)");

  if (!options.allow_nonfinite) {
    const auto& v = out.pixels.values();
    const auto bad = std::count_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); });
    if (bad > 0)
      core::fail(ErrorCode::kInvalidArgument, path + ": " + std::to_string(bad) + " of " +
                                                  std::to_string(v.size()) + " pixels in " + what +
                                                  " are NaN or Inf (undefined pixels are not allowed)");
  }
  out.header = detail::read_current_header(f, path);
  file.close();
  return out;
}

Header read_header(const std::string& path, const HduSelector& hdu) {
  FitsFile file = FitsFile::open_read(path);
  select_hdu(file, hdu, /*need_image=*/hdu.is_first_image());
  Header h = detail::read_current_header(file.get(), path);
  file.close();
  return h;
}

ImageShape read_image_shape(const std::string& path, const HduSelector& hdu) {
  FitsFile file = FitsFile::open_read(path);
  const HduInfo info = select_hdu(file, hdu, /*need_image=*/true);
  // The same refusals as read_image, so a shape check does not admit what cannot be read.
  detail::check_compressed_image(file.get(), path, "HDU " + std::to_string(info.index), /*check_streams=*/false);
  file.close();
  return {info.naxes[0], info.naxes[1], info.index};
}

void write_image(const std::string& path, const core::ImageD& image, const Header& header,
                 const ImageWriteOptions& options) {
  if (image.nx() <= 0 || image.ny() <= 0)
    core::fail(ErrorCode::kInvalidArgument, path + ": refusing to write an empty image (" +
                                                std::to_string(image.nx()) + "x" + std::to_string(image.ny()) + ")");
  const Header cards = detail::with_standard_cards(header);
  AtomicOutput out(path, options.overwrite);
  {
    FitsFile file = FitsFile::create(out.temp_path());
    fitsfile* f = file.get();
    int status = 0;
    const bool f32 = options.pixel_type == PixelType::kFloat32;
    LONGLONG naxes[2] = {image.nx(), image.ny()};
    fits_create_imgll(f, f32 ? FLOAT_IMG : DOUBLE_IMG, 2, naxes, &status);
    if (!options.extname.empty())
      fits_write_key_str(f, "EXTNAME", options.extname.c_str(), "name of this HDU", &status);
    detail::check_fits(status, ErrorCode::kInternal, path, "cannot create image HDU");
    detail::write_header_cards(f, cards, path);

    const LONGLONG total = naxes[0] * naxes[1];
    if (f32) {
      // Convert in row blocks to bound the extra memory.
      const LONGLONG block = std::max<LONGLONG>(naxes[0], (1 << 20) / naxes[0] * naxes[0]);
      std::vector<float> buf(static_cast<std::size_t>(std::min(block, total)));
      for (LONGLONG start = 0; start < total; start += block) {
        const LONGLONG n = std::min(block, total - start);
        for (LONGLONG k = 0; k < n; ++k) {
          const double v = image.data()[start + k];
          const float fv = static_cast<float>(v);
          if (std::isinf(fv) && std::isfinite(v))
            core::fail(ErrorCode::kInvalidArgument,
                       path + ": pixel value " + std::to_string(v) + " is outside the float32 range");
          buf[static_cast<std::size_t>(k)] = fv;
        }
        fits_write_img(f, TFLOAT, start + 1, n, buf.data(), &status);
        detail::check_fits(status, ErrorCode::kInternal, path, "cannot write pixels");
      }
    } else {
      fits_write_img(f, TDOUBLE, 1, total, const_cast<double*>(image.data()), &status);
      detail::check_fits(status, ErrorCode::kInternal, path, "cannot write pixels");
    }
    fits_write_chksum(f, &status);
    detail::check_fits(status, ErrorCode::kInternal, path, "cannot write CHECKSUM/DATASUM");
    file.close();
  }
  out.commit();
}

std::string cfitsio_version() {
  float v = 0;
  fits_get_version(&v);
  // The float encodes major.minor(2 digits)micro(1 digit in 4.x): 4.020 -> 4.2.0.
  const int major = static_cast<int>(v);
  const int rest = static_cast<int>(std::lround((v - major) * 1000));
  if (major >= 4) return std::to_string(major) + "." + std::to_string(rest / 10) + "." + std::to_string(rest % 10);
  return std::to_string(major) + "." + std::to_string(rest / 10);
}

}  // namespace anacal::io
