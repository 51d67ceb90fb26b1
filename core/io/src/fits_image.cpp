#include "anacal/io/fits_image.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <type_traits>
#include <vector>

#include "anacal/core/chunk_worker.h"
#include "anacal/core/error.h"
#include "anacal/core/input_file.h"
#include "anacal/core/sha256.h"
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

// The pixels of an uncompressed image HDU decoded from big-endian bytes as CFITSIO decodes them
// for a TDOUBLE read (getcold.c: (double) raw, or raw * BSCALE + BZERO unless BSCALE = 1 and
// BZERO = 0; integer BLANK -> NaN; float NaN/Inf kept), bit for bit (tests compare the two).
struct RawLayout {
  int bitpix = 0;
  std::int64_t data_start = 0;  // byte offset of the first pixel
  double scale = 1, zero = 0;
  std::optional<long long> blank;  // integer images only
};

template <typename Raw, typename Bits>
std::int64_t decode_block(const unsigned char* in, std::size_t n, double* out, const RawLayout& l) {
  const bool scaled = !(l.scale == 1. && l.zero == 0.);
  std::int64_t nonfinite = 0;
  for (std::size_t k = 0; k < n; ++k) {
    Bits bits;
    std::memcpy(&bits, in + k * sizeof(Bits), sizeof(Bits));
    if constexpr (sizeof(Bits) == 2) bits = __builtin_bswap16(bits);
    if constexpr (sizeof(Bits) == 4) bits = __builtin_bswap32(bits);
    if constexpr (sizeof(Bits) == 8) bits = __builtin_bswap64(bits);
    Raw raw;
    std::memcpy(&raw, &bits, sizeof(Raw));
    double v;
    if constexpr (std::is_integral_v<Raw>) {
      // CFITSIO compares with BLANK cast to the pixel type (an out-of-range BLANK wraps as there).
      if (l.blank && raw == static_cast<Raw>(*l.blank)) {
        out[k] = std::numeric_limits<double>::quiet_NaN();
        ++nonfinite;
        continue;
      }
    }
    v = scaled ? static_cast<double>(raw) * l.scale + l.zero : static_cast<double>(raw);
    nonfinite += !std::isfinite(v);
    out[k] = v;
  }
  return nonfinite;
}

std::int64_t decode(const unsigned char* in, std::size_t n, double* out, const RawLayout& l) {
  switch (l.bitpix) {
    case 8: return decode_block<std::uint8_t, std::uint8_t>(in, n, out, l);
    case 16: return decode_block<std::int16_t, std::uint16_t>(in, n, out, l);
    case 32: return decode_block<std::int32_t, std::uint32_t>(in, n, out, l);
    case -32: return decode_block<float, std::uint32_t>(in, n, out, l);
    case -64: return decode_block<double, std::uint64_t>(in, n, out, l);
  }
  core::fail(ErrorCode::kInternal, "decode: BITPIX " + std::to_string(l.bitpix));
}

// The layout when the single pass can read the HDU (an uncompressed image of a BITPIX whose
// conversion decode() repeats); nullopt sends the read through CFITSIO.
std::optional<RawLayout> raw_layout(fitsfile* f, int bitpix, bool compressed) {
  if (compressed || (bitpix != 8 && bitpix != 16 && bitpix != 32 && bitpix != -32 && bitpix != -64)) return std::nullopt;
  RawLayout l;
  l.bitpix = bitpix;
  int status = 0;
  LONGLONG headstart = 0, datastart = 0, dataend = 0;
  if (fits_get_hduaddrll(f, &headstart, &datastart, &dataend, &status) != 0) return std::nullopt;
  l.data_start = datastart;
  // The keywords CFITSIO scales with (parsed by CFITSIO itself, so the numbers are its numbers).
  double v = 0;
  if (fits_read_key_dbl(f, "BSCALE", &v, nullptr, &status) == 0) l.scale = v;
  status = 0;
  if (fits_read_key_dbl(f, "BZERO", &v, nullptr, &status) == 0) l.zero = v;
  status = 0;
  if (bitpix > 0) {
    LONGLONG blank = 0;
    if (fits_read_key_lnglng(f, "BLANK", &blank, nullptr, &status) == 0) l.blank = blank;
    status = 0;
  }
  return l;
}

// Reads the whole file once in 1 MiB chunks (a multiple of every pixel size, and the data start at
// a 2880-byte block, so no pixel straddles two chunks): the pixels are decoded on this thread while
// a second one hashes the chunks (when `sha` is set).
std::int64_t read_single_pass(const std::string& path, const RawLayout& l, std::int64_t pixels, double* out,
                              std::string* sha) {
  core::InputFile in(path);
  const std::int64_t width = std::abs(l.bitpix) / 8;
  const std::int64_t data_end = l.data_start + pixels * width;
  if (data_end > in.size())
    core::fail(ErrorCode::kDataLoss, path + ": truncated FITS file: the pixels end at byte " + std::to_string(data_end) +
                                         " but the file has " + std::to_string(in.size()) + " bytes");
  core::Sha256 hash;
  std::optional<core::ChunkWorker> hasher;
  if (sha) hasher.emplace([&hash](const std::string& c) { hash.update(c.data(), c.size()); }, 2);
  constexpr std::size_t kChunk = std::size_t{1} << 20;
  std::string buffer;
  std::int64_t offset = 0, nonfinite = 0;
  for (;;) {
    if (hasher) buffer = hasher->recycled();
    buffer.resize(kChunk);
    std::size_t got = 0;  // fill the whole chunk (a short read is not the end)
    while (got < kChunk) {
      const std::size_t n = in.read(buffer.data() + got, kChunk - got);
      if (n == 0) break;
      got += n;
    }
    if (got == 0) break;
    buffer.resize(got);
    // The part of [offset, offset + got) that holds pixels.
    const std::int64_t lo = std::max(offset, l.data_start), hi = std::min(offset + static_cast<std::int64_t>(got), data_end);
    if (hi > lo) {
      const std::int64_t first = (lo - l.data_start) / width;
      nonfinite += decode(reinterpret_cast<const unsigned char*>(buffer.data()) + (lo - offset),
                          static_cast<std::size_t>((hi - lo) / width), out + first, l);
    }
    offset += static_cast<std::int64_t>(got);
    if (hasher) {
      hasher->push(std::move(buffer));
      buffer = std::string();
    }
  }
  if (hasher) {
    hasher->finish();
    *sha = hash.hex_digest();
  }
  return nonfinite;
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

  std::int64_t bad = 0;
  const std::optional<RawLayout> layout =
      options.single_pass ? raw_layout(f, info.bitpix, compressed != 0) : std::nullopt;
  if (layout) {
    bad = read_single_pass(path, *layout, nx * ny, out.pixels.data(), options.file_sha256);
  } else {
    // Integer images may mark undefined pixels with BLANK; they become NaN (then counted below).
    double nan = std::numeric_limits<double>::quiet_NaN();
    const bool integer = info.bitpix > 0;
    LONGLONG first[2] = {1, 1};
    int anynul = 0;
    fits_read_pixll(f, TDOUBLE, first, static_cast<LONGLONG>(nx * ny), integer || compressed ? &nan : nullptr,
                    out.pixels.data(), &anynul, &status);
    detail::check_fits(status, ErrorCode::kDataLoss, path, "cannot read the pixels of " + what + " (truncated or corrupt)");
    const auto& v = out.pixels.values();
    bad = std::count_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); });
    if (options.file_sha256) *options.file_sha256 = core::sha256_file_hex(path);
  }
  if (options.nonfinite_pixels) *options.nonfinite_pixels = bad;

  if (!options.allow_nonfinite) {
    const auto& v = out.pixels.values();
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
