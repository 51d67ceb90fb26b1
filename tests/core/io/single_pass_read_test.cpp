// read_image's single pass (one read of the file: pixels decoded here, SHA-256 on a second thread)
// must give exactly what CFITSIO's TDOUBLE read gives, bit for bit, for every BITPIX it takes, with
// and without BSCALE/BZERO and BLANK, special float values, images larger than one 1 MiB chunk and
// images in an extension; and the digest must be the file's SHA-256.
#include <fitsio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "anacal/core/sha256.h"
#include "anacal/io/fits_image.h"
#include "io_test_util.h"

namespace anacal::io {
namespace {

using testing::TempDir;
using testing::write_raw_fits;

struct Case {
  int bitpix;
  double scale, zero;
  bool blank;
  bool extension;  // the image in HDU 1 after an empty primary
  std::int64_t nx, ny;
};

std::string describe(const Case& c) {
  return "BITPIX " + std::to_string(c.bitpix) + " BSCALE " + std::to_string(c.scale) + " BZERO " +
         std::to_string(c.zero) + (c.blank ? " BLANK" : "") + (c.extension ? " in HDU 1" : "") + " " +
         std::to_string(c.nx) + "x" + std::to_string(c.ny);
}

// Stored values of every kind: the type's extremes, zero, negative zero, NaN, Inf, denormals.
void write_case(const std::string& path, const Case& c) {
  write_raw_fits(path, [&](fitsfile* f, int* status) {
    long naxes[2] = {static_cast<long>(c.nx), static_cast<long>(c.ny)};
    if (c.extension) {
      fits_create_img(f, 8, 0, nullptr, status);
      fits_create_img(f, c.bitpix, 2, naxes, status);
    } else {
      fits_create_img(f, c.bitpix, 2, naxes, status);
    }
    if (c.scale != 1.0 || c.zero != 0.0) {
      fits_write_key_dbl(f, "BSCALE", c.scale, -17, "", status);
      fits_write_key_dbl(f, "BZERO", c.zero, -17, "", status);
    }
    fits_set_bscale(f, 1.0, 0.0, status);  // write the stored values as given
    const long long blank = c.bitpix == 8 ? 255 : c.bitpix == 16 ? -32768 : -7;
    if (c.blank) {
      fits_write_key_lng(f, "BLANK", blank, "", status);
      fits_set_imgnull(f, blank, status);
    }
    const std::int64_t n = c.nx * c.ny;
    std::uint32_t x = 17;
    auto next = [&x] { return x = x * 1664525u + 1013904223u; };
    if (c.bitpix > 0) {
      std::vector<long long> v(static_cast<std::size_t>(n));
      const long long lo = c.bitpix == 8 ? 0 : c.bitpix == 16 ? -32768 : std::numeric_limits<std::int32_t>::min();
      const long long hi = c.bitpix == 8 ? 255 : c.bitpix == 16 ? 32767 : std::numeric_limits<std::int32_t>::max();
      for (std::int64_t k = 0; k < n; ++k) {
        const long long r = static_cast<long long>(next());
        v[k] = k % 97 == 0 ? lo : k % 89 == 0 ? hi : k % 83 == 0 ? 0 : lo + r % (hi - lo + 1);
        if (c.blank && k % 101 == 0) v[k] = blank;
      }
      fits_write_img(f, TLONGLONG, 1, n, v.data(), status);
    } else {
      std::vector<double> v(static_cast<std::size_t>(n));
      const double specials[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                 -std::numeric_limits<double>::infinity(), -0.0, 1e-40 /* float denormal */,
                                 5e-324, std::numeric_limits<float>::max(), 0.0};
      for (std::int64_t k = 0; k < n; ++k)
        v[k] = k % 53 == 0 ? specials[(k / 53) % 8] : (static_cast<double>(next()) / 4294967296.0 - 0.5) * 7.3;
      if (c.bitpix == -32) {
        std::vector<float> fv(v.begin(), v.end());
        fits_write_img(f, TFLOAT, 1, n, fv.data(), status);
      } else {
        fits_write_img(f, TDOUBLE, 1, n, v.data(), status);
      }
    }
  });
}

class SinglePassRead : public ::testing::TestWithParam<Case> {};

TEST_P(SinglePassRead, IsBitIdenticalToCfitsioAndHashesTheFile) {
  const Case c = GetParam();
  TempDir dir;
  const std::string path = dir.file("image.fits");
  write_case(path, c);

  ImageReadOptions fast;
  fast.allow_nonfinite = true;
  std::string sha;
  std::int64_t nonfinite = -1;
  fast.file_sha256 = &sha;
  fast.nonfinite_pixels = &nonfinite;
  ImageReadOptions cfitsio = fast;
  cfitsio.single_pass = false;
  std::string sha_cfitsio;
  std::int64_t nonfinite_cfitsio = -1;
  cfitsio.file_sha256 = &sha_cfitsio;
  cfitsio.nonfinite_pixels = &nonfinite_cfitsio;

  const FitsImage a = read_image(path, fast);
  const FitsImage b = read_image(path, cfitsio);
  ASSERT_EQ(a.pixels.size(), b.pixels.size()) << describe(c);
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(double)), 0) << describe(c);
  std::int64_t expected_nonfinite = 0;
  for (double v : b.pixels.values()) expected_nonfinite += !std::isfinite(v);
  EXPECT_EQ(nonfinite, expected_nonfinite) << describe(c);
  EXPECT_EQ(nonfinite_cfitsio, expected_nonfinite) << describe(c);
  EXPECT_EQ(sha, core::sha256_file_hex(path)) << describe(c);
  EXPECT_EQ(sha_cfitsio, sha) << describe(c);
  EXPECT_EQ(a.hdu_index, b.hdu_index);
  EXPECT_EQ(a.header.cards().size(), b.header.cards().size());
}

// 1100 x 700 pixels: more than one 1 MiB chunk for every pixel size.
INSTANTIATE_TEST_SUITE_P(
    Bitpix, SinglePassRead,
    ::testing::Values(Case{8, 1, 0, false, false, 1100, 700}, Case{8, 1, -128, true, false, 1100, 700},
                      Case{16, 1, 0, false, false, 1100, 700}, Case{16, 2e-4, 0, false, false, 1100, 700},
                      Case{16, 1, 32768, true, true, 1100, 700}, Case{16, 0.37, -12.5, true, false, 33, 17},
                      Case{32, 1, 0, false, false, 1100, 700}, Case{32, 1, 2147483648.0, false, false, 1100, 700},
                      Case{32, 3e-9, 1.5, true, true, 1100, 700}, Case{-32, 1, 0, false, false, 1100, 700},
                      Case{-32, 1, 0, false, true, 1100, 700}, Case{-32, 0.5, 3, false, false, 1100, 700},
                      Case{-64, 1, 0, false, false, 1100, 700}, Case{-64, 1.25, -1e10, false, true, 1100, 700},
                      Case{-32, 1, 0, false, false, 1, 1}));

// A file cut inside the pixels is refused as truncated by either path, never half-read.
TEST(SinglePassReadErrors, TruncatedPixelsAreDataLoss) {
  TempDir dir;
  const std::string path = dir.file("cut.fits");
  write_case(path, Case{-32, 1, 0, false, false, 1100, 700});
  const std::string bytes = testing::read_bytes(path);
  testing::write_bytes(path, bytes.substr(0, bytes.size() - 2880 * 100));
  std::string sha;
  ImageReadOptions o;
  o.file_sha256 = &sha;
  testing::expect_error([&] { read_image(path, o); }, core::ErrorCode::kDataLoss, {path, "truncated"});
}

}  // namespace
}  // namespace anacal::io
