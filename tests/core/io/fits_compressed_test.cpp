// Tile-compressed images: valid RICE/GZIP files read exactly like their uncompressed originals,
// and every mutation that made CFITSIO 4.2.0's decoders overwrite or over-read the heap (run
// under valgrind before the fix) is refused with a typed error naming the file and HDU before
// CFITSIO decodes a tile. Inputs are written with CFITSIO, then header cards or table bytes are
// edited in place.
#include <fitsio.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "anacal/io/fits_image.h"
#include "io_test_util.h"

namespace anacal::io {
namespace {

using core::ErrorCode;
using testing::expect_error;
using testing::read_bytes;
using testing::TempDir;
using testing::write_bytes;
using testing::write_raw_fits;

struct CompressedSpec {
  int algorithm = RICE_1;
  int bitpix = SHORT_IMG;
  long nx = 64, ny = 48;
  long tile_x = 0, tile_y = 0;  // 0: CFITSIO's default (whole rows)
  bool lossless_float = false;
};

std::vector<double> test_pixels(long nx, long ny, bool integer) {
  std::vector<double> v(static_cast<std::size_t>(nx * ny));
  for (long y = 0; y < ny; ++y)
    for (long x = 0; x < nx; ++x) {
      const double base = static_cast<double>((x * 7 + y * 13) % 101);  // fits BYTE_IMG
      v[static_cast<std::size_t>(y * nx + x)] = integer ? base : (base - 50) * 0.37 + 0.001 * x;
    }
  return v;
}

// CFITSIO's compressed writers need the pixels in the image's own type (no implicit conversion).
template <typename T>
void write_as(fitsfile* f, int datatype, const std::vector<double>& v, int* st) {
  std::vector<T> typed(v.begin(), v.end());
  fits_write_img(f, datatype, 1, static_cast<LONGLONG>(typed.size()), typed.data(), st);
}
void write_pixels(fitsfile* f, int bitpix, const std::vector<double>& v, int* st) {
  switch (bitpix) {
    case BYTE_IMG: return write_as<unsigned char>(f, TBYTE, v, st);
    case SHORT_IMG: return write_as<short>(f, TSHORT, v, st);
    case LONG_IMG: return write_as<int>(f, TINT, v, st);
    case FLOAT_IMG: return write_as<float>(f, TFLOAT, v, st);
    default: return write_as<double>(f, TDOUBLE, v, st);
  }
}

void write_compressed(const std::string& path, const CompressedSpec& s) {
  const auto v = test_pixels(s.nx, s.ny, s.bitpix > 0);
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    fits_set_compression_type(f, s.algorithm, st);
    if (s.tile_x > 0) {
      long tile[2] = {s.tile_x, s.tile_y};
      fits_set_tile_dim(f, 2, tile, st);
    }
    if (s.lossless_float) fits_set_quantize_level(f, 0.0f, st);
    long naxes[2] = {s.nx, s.ny};
    fits_create_img(f, s.bitpix, 2, naxes, st);
    write_pixels(f, s.bitpix, v, st);
  });
}

void write_plain(const std::string& path, int bitpix, long nx, long ny) {
  const auto v = test_pixels(nx, ny, bitpix > 0);
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    long naxes[2] = {nx, ny};
    fits_create_img(f, bitpix, 2, naxes, st);
    write_pixels(f, bitpix, v, st);
  });
}

// Replaces the value of header card `key` (the first one, in any HDU) by `value` in the file's bytes.
void set_card(const std::string& path, const std::string& key, const std::string& value) {
  std::string bytes = read_bytes(path);
  std::string prefix = key;
  prefix.resize(8, ' ');
  prefix += "=";
  for (std::size_t at = 0; at + 80 <= bytes.size(); at += 80) {
    if (bytes.compare(at, prefix.size(), prefix) != 0) continue;
    std::string card = prefix + " " + value;
    card.resize(80, ' ');
    bytes.replace(at, 80, card);
    write_bytes(path, bytes);
    return;
  }
  FAIL() << "no card " << key << " in " << path;
}

// Offset of HDU 1's table data and heap in the file.
struct TableLayout {
  long long data_start = 0, heap_start = 0;
};
TableLayout table_layout(const std::string& path) {
  fitsfile* f = nullptr;
  int st = 0;
  TableLayout out;
  fits_open_diskfile(&f, path.c_str(), READONLY, &st);
  int type = 0;
  fits_movabs_hdu(f, 2, &type, &st);
  LONGLONG head = 0, data = 0, end = 0;
  fits_get_hduaddrll(f, &head, &data, &end, &st);
  long long naxis1 = 0, naxis2 = 0, theap = 0;
  fits_read_key(f, TLONGLONG, "NAXIS1", &naxis1, nullptr, &st);
  fits_read_key(f, TLONGLONG, "NAXIS2", &naxis2, nullptr, &st);
  int st2 = 0;
  if (fits_read_key(f, TLONGLONG, "THEAP", &theap, nullptr, &st2) != 0) theap = naxis1 * naxis2;
  fits_close_file(f, &st);
  fits_clear_errmsg();
  EXPECT_EQ(st, 0);
  out.data_start = data;
  out.heap_start = data + theap;
  return out;
}

void put_be32(std::string& bytes, long long at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[static_cast<std::size_t>(at + i)] = static_cast<char>((v >> (24 - 8 * i)) & 0xff);
}

void expect_same_pixels(const FitsImage& a, const FitsImage& b) {
  ASSERT_EQ(a.pixels.nx(), b.pixels.nx());
  ASSERT_EQ(a.pixels.ny(), b.pixels.ny());
  EXPECT_EQ(a.pixels.values(), b.pixels.values());
}

// --- valid files ---------------------------------------------------------------------------

// Lossless compressions must not change a single pixel (integers: RICE_1, GZIP_1, GZIP_2; both
// whole-row and square tiles with partial edge tiles).
TEST(CompressedImage, LosslessIntegerCompressionReadsLikeTheOriginal) {
  TempDir dir;
  for (int bitpix : {BYTE_IMG, SHORT_IMG, LONG_IMG}) {
    const auto plain = dir.file("plain" + std::to_string(bitpix) + ".fits");
    write_plain(plain, bitpix, 64, 48);
    const FitsImage original = read_image(plain);
    for (int algorithm : {RICE_1, GZIP_1, GZIP_2}) {
      for (long tile : {0L, 20L}) {
        SCOPED_TRACE("bitpix " + std::to_string(bitpix) + " algorithm " + std::to_string(algorithm) + " tile " +
                     std::to_string(tile));
        const auto path = dir.file("c" + std::to_string(bitpix) + "_" + std::to_string(algorithm) + "_" +
                                   std::to_string(tile) + ".fits");
        write_compressed(path, {algorithm, bitpix, 64, 48, tile, tile});
        const FitsImage r = read_image(path);
        EXPECT_EQ(r.hdu_index, 1);
        expect_same_pixels(r, original);
        const ImageShape shape = read_image_shape(path);
        EXPECT_EQ(shape.nx, 64);
        EXPECT_EQ(shape.ny, 48);
      }
    }
  }
}

TEST(CompressedImage, LosslessGzipFloatReadsLikeTheOriginal) {
  TempDir dir;
  for (int bitpix : {FLOAT_IMG, DOUBLE_IMG}) {
    const auto plain = dir.file("plain.fits");
    std::remove(plain.c_str());
    write_plain(plain, bitpix, 64, 48);
    const FitsImage original = read_image(plain);
    for (int algorithm : {GZIP_1, GZIP_2}) {
      const auto path = dir.file("g" + std::to_string(bitpix) + std::to_string(algorithm) + ".fits");
      CompressedSpec s{algorithm, bitpix, 64, 48};
      s.lossless_float = true;
      write_compressed(path, s);
      expect_same_pixels(read_image(path), original);
    }
  }
}

// Quantised (dithered) RICE floats use ZSCALE/ZZERO columns and ZDITHER0; they must pass the
// checks and stay within the quantisation step of the original.
TEST(CompressedImage, QuantisedRiceFloatIsAccepted) {
  TempDir dir;
  const auto path = dir.file("q.fits");
  write_compressed(path, {RICE_1, FLOAT_IMG, 64, 48});
  const FitsImage r = read_image(path);
  const auto expected = test_pixels(64, 48, false);
  double worst = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) worst = std::max(worst, std::abs(r.pixels.values()[i] - expected[i]));
  EXPECT_LT(worst, 1.0);
}

// --- refused algorithms --------------------------------------------------------------------

TEST(CompressedImage, HcompressAndPlioAreRefusedWithARemedy) {
  TempDir dir;
  for (int algorithm : {HCOMPRESS_1, PLIO_1}) {
    const auto path = dir.file("a" + std::to_string(algorithm) + ".fits");
    write_compressed(path, {algorithm, SHORT_IMG, 64, 48, 16, 16});
    const std::string name = algorithm == PLIO_1 ? "PLIO_1" : "HCOMPRESS_1";
    expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "HDU 1", name, "funpack"});
    expect_error([&] { read_image_shape(path); }, ErrorCode::kInvalidArgument, {path, name});
  }
}

// The reported crash: ZNAXISn smaller than the HCOMPRESS tiles makes the decoder write a whole
// tile (from the stream's own nx, ny) into a buffer sized for the clipped tile (SIGABRT from
// glibc's heap checks before the fix). The tile check fires first.
TEST(CompressedImage, HcompressWithShrunkImageIsRefusedNotDecoded) {
  TempDir dir;
  const auto path = dir.file("h.fits");
  write_compressed(path, {HCOMPRESS_1, SHORT_IMG, 64, 48, 64, 48});
  set_card(path, "ZNAXIS1", "8");
  set_card(path, "ZNAXIS2", "8");
  expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "HDU 1", "ZTILE1"});
}

// --- mutated headers -----------------------------------------------------------------------

struct HeaderMutation {
  const char* name;
  std::vector<std::pair<std::string, std::string>> cards;
  std::string expected_text;
  CompressedSpec spec;
};

TEST(CompressedImage, MutatedHeadersAreRefusedBeforeDecoding) {
  const CompressedSpec rice_rows{RICE_1, SHORT_IMG, 64, 48};
  const CompressedSpec rice_tiles{RICE_1, SHORT_IMG, 64, 48, 16, 16};
  const CompressedSpec rice_float{RICE_1, FLOAT_IMG, 64, 48, 16, 16};
  const std::vector<HeaderMutation> cases = {
      {"image narrower than its tiles", {{"ZNAXIS1", "8"}}, "ZTILE1", rice_rows},
      {"tiles taller than the image", {{"ZTILE2", "64"}}, "ZTILE2", rice_tiles},
      {"ZTILE2 edited: rows no longer match", {{"ZTILE2", "8"}}, "rows", rice_tiles},
      {"zero tile", {{"ZTILE1", "0"}}, "ZTILE1", rice_tiles},
      {"negative tile", {{"ZTILE1", "-16"}}, "ZTILE1", rice_tiles},
      {"image and tiles grown together", {{"ZNAXIS1", "4096"}, {"ZTILE1", "1024"}}, "rows", rice_tiles},
      {"zero image size", {{"ZNAXIS2", "0"}}, "ZNAXIS2", rice_rows},
      {"3-D", {{"ZNAXIS", "3"}}, "ZNAXIS", rice_tiles},
      {"bad ZBITPIX", {{"ZBITPIX", "12"}}, "ZBITPIX", rice_tiles},
      {"unknown algorithm", {{"ZCMPTYPE", "'BZIP2_1 '"}}, "ZCMPTYPE", rice_tiles},
      {"Rice block size 0", {{"ZVAL1", "0"}}, "ZVAL1", rice_tiles},
      {"Rice block size huge", {{"ZVAL1", "100000"}}, "ZVAL1", rice_tiles},
      {"Rice bytes per pixel 3", {{"ZVAL2", "3"}}, "ZVAL2", rice_tiles},
      {"negative dither offset", {{"ZDITHER0", "-7"}}, "ZDITHER0", rice_float},
      {"dither offset past the random table", {{"ZDITHER0", "20000"}}, "ZDITHER0", rice_float},
      {"unknown quantisation", {{"ZQUANTIZ", "'BOGUS   '"}}, "ZQUANTIZ", rice_float},
      {"non-integer tile", {{"ZTILE1", "16.5"}}, "ZTILE1", rice_tiles},
  };
  TempDir dir;
  int i = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const auto path = dir.file("m" + std::to_string(i++) + ".fits");
    write_compressed(path, c.spec);
    for (const auto& [key, value] : c.cards) set_card(path, key, value);
    try {
      read_image(path);
      ADD_FAILURE() << "accepted";
    } catch (const core::Error& e) {
      // CFITSIO itself rejects some of these while opening the HDU (kDataLoss); the rest must be
      // refused by the checks, naming the keyword.
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      if (e.code() != ErrorCode::kDataLoss) {
        EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << msg;
        EXPECT_NE(msg.find("HDU 1"), std::string::npos) << msg;
        EXPECT_NE(msg.find(c.expected_text), std::string::npos) << msg;
      }
    }
  }
}

// CFITSIO takes ZIMAGE = T from its first character even without a '/' before the comment, and
// opens 'A3DTABLE' extensions as binary tables: the checks must see those too (fuzz_fits_image
// found the SIGFPE of ZTILE1 = 0 behind such a ZIMAGE card).
TEST(CompressedImage, OddZimageAndXtensionCardsAreStillChecked) {
  TempDir dir;
  const auto path = dir.file("odd.fits");
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"ZIMAGE", "                   T x extension contains a compressed image"},
           {"XTENSION", "'A3DTABLE'"}}) {
    SCOPED_TRACE(key);
    std::remove(path.c_str());
    write_compressed(path, {RICE_1, SHORT_IMG, 64, 48, 16, 16});
    set_card(path, key, value);
    set_card(path, "ZTILE1", "0");
    expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "HDU 1", "ZTILE1"});
  }
  // CFITSIO ends the name at the blank: "ZIMAGE \xe9=" is ZIMAGE to it.
  std::remove(path.c_str());
  write_compressed(path, {RICE_1, SHORT_IMG, 64, 48, 16, 16});
  set_card(path, "ZTILE2", "0");
  {
    std::string raw = read_bytes(path);
    const std::size_t z = raw.find("ZIMAGE  =");
    ASSERT_NE(z, std::string::npos);
    raw[z + 7] = '\xe9';
    write_bytes(path, raw);
  }
  expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "HDU 1", "ZTILE2"});
  // A ZTILE1 card CFITSIO finds but cannot parse (a control character in column 10) gave it a
  // zero tile size: SIGFPE (fuzz_fits_image).
  std::remove(path.c_str());
  write_compressed(path, {RICE_1, SHORT_IMG, 64, 48, 16, 16});
  std::string bytes = read_bytes(path);
  const std::size_t at = bytes.find("ZTILE1  =");
  ASSERT_NE(at, std::string::npos);
  bytes[at + 9] = '\x7f';
  write_bytes(path, bytes);
  expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "HDU 1", "ZTILE1"});
}

// --- mutated table data --------------------------------------------------------------------

TEST(CompressedImage, DescriptorsOutsideTheHeapAreRefused) {
  TempDir dir;
  struct Case {
    const char* name;
    std::uint32_t count, offset;
  };
  for (const Case& c : {Case{"offset past the heap", 100, 0x7fff0000u}, Case{"length past the heap", 0x7fff0000u, 0},
                        Case{"negative offset", 100, 0xfffffff0u}}) {
    SCOPED_TRACE(c.name);
    const auto path = dir.file(std::string(c.name) + ".fits");
    write_compressed(path, {RICE_1, SHORT_IMG, 64, 48, 16, 16});
    const TableLayout layout = table_layout(path);
    std::string bytes = read_bytes(path);
    put_be32(bytes, layout.data_start + 8 * 3, c.count);  // the 4th tile's descriptor
    put_be32(bytes, layout.data_start + 8 * 3 + 4, c.offset);
    write_bytes(path, bytes);
    expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "HDU 1", "tile 4", "heap"});
  }
}

// A Rice stream cut short (its descriptor says 4 bytes): CFITSIO's decoder reads past the tile's
// bytes before noticing; the stream is proven within its bytes first.
TEST(CompressedImage, TruncatedRiceStreamIsRefused) {
  TempDir dir;
  const auto path = dir.file("cut.fits");
  write_compressed(path, {RICE_1, SHORT_IMG, 64, 48, 16, 16});
  const TableLayout layout = table_layout(path);
  std::string bytes = read_bytes(path);
  put_be32(bytes, layout.data_start + 8 * 2, 4);
  write_bytes(path, bytes);
  expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "HDU 1", "tile 3", "RICE_1"});
}

// A GZIP tile cut short: CFITSIO 4.2.0 then tests an uninitialised size (valgrind) and could
// unshuffle past its buffer; the stream is inflated into a bounded buffer first.
TEST(CompressedImage, TruncatedGzipStreamIsRefused) {
  TempDir dir;
  for (int algorithm : {GZIP_1, GZIP_2}) {
    const auto path = dir.file("cut" + std::to_string(algorithm) + ".fits");
    write_compressed(path, {algorithm, SHORT_IMG, 64, 48, 16, 16});
    const TableLayout layout = table_layout(path);
    std::string bytes = read_bytes(path);
    put_be32(bytes, layout.data_start + 8 * 1, 30);  // the 2nd tile keeps its first 30 bytes
    write_bytes(path, bytes);
    expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "HDU 1", "tile 2", "GZIP"});
  }
}

// --- scaling -------------------------------------------------------------------------------

// BSCALE = 0 made every pixel BZERO without a word; non-numeric scaling is refused too.
TEST(Scaling, ZeroOrInvalidBscaleIsRefused) {
  TempDir dir;
  const auto path = dir.file("bscale0.fits");
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    long naxes[2] = {8, 8};
    fits_create_img(f, SHORT_IMG, 2, naxes, st);
    double one = 1.0, zero = 0.0;
    fits_write_key(f, TDOUBLE, "BSCALE", &one, nullptr, st);
    fits_write_key(f, TDOUBLE, "BZERO", &zero, nullptr, st);
    std::vector<short> v(64, 3);
    fits_write_img(f, TSHORT, 1, 64, v.data(), st);
  });
  EXPECT_EQ(read_image(path).pixels(0, 0), 3.0);
  const std::string good = read_bytes(path);

  set_card(path, "BSCALE", "0.0");
  expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "HDU 0", "BSCALE = 0"});

  for (const char* bad : {"'text'", "1E999"}) {
    SCOPED_TRACE(bad);
    write_bytes(path, good);
    set_card(path, "BZERO", bad);
    try {
      read_image(path);
      ADD_FAILURE() << "accepted BZERO = " << bad;
    } catch (const core::Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace anacal::io
