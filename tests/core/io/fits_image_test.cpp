// Image reading/writing: round trips for every BITPIX, HDU selection, header keywords, pixel scale,
// the reference files, and file-name handling.
#include <fitsio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "anacal/core/version.h"
#include "anacal/io/fits_image.h"
#include "io_test_util.h"

namespace anacal::io {
namespace {

using core::ErrorCode;
using testing::expect_error;
using testing::TempDir;
using testing::write_raw_fits;

core::ImageD ramp(std::int64_t nx, std::int64_t ny) {
  core::ImageD im(nx, ny);
  for (std::int64_t y = 0; y < ny; ++y)
    for (std::int64_t x = 0; x < nx; ++x) im(y, x) = 0.1 * x - 3.7 * y + 1e-3 * x * y + 1.0 / 3.0;
  return im;
}

TEST(FitsImage, Float64RoundTripIsExactAndKeepsHeader) {
  TempDir dir;
  const auto path = dir.file("f64.fits");
  const auto im = ramp(7, 5);
  Header h;
  h.set("FLAG", true, "a bool");
  h.set("COUNT", 42, "an int");
  h.set("BIGINT", std::int64_t{1} << 50);
  h.set("PIXSCALE", 0.2, "arcsec");
  h.set("THIRD", 1.0 / 3.0);
  h.set("NAME", "it's a name");
  h.add_history("made by a test");
  write_image(path, im, h);

  const FitsImage r = read_image(path);
  EXPECT_EQ(r.bitpix, -64);
  EXPECT_EQ(r.hdu_index, 0);
  ASSERT_EQ(r.pixels.nx(), 7);
  ASSERT_EQ(r.pixels.ny(), 5);
  for (std::int64_t y = 0; y < 5; ++y)
    for (std::int64_t x = 0; x < 7; ++x) EXPECT_EQ(r.pixels(y, x), im(y, x)) << x << "," << y;
  EXPECT_EQ(r.header.get_bool("FLAG"), true);
  EXPECT_EQ(r.header.get_int("COUNT"), 42);
  EXPECT_EQ(r.header.get_int("BIGINT"), std::int64_t{1} << 50);
  EXPECT_EQ(r.header.get_double("PIXSCALE"), 0.2);
  EXPECT_EQ(r.header.get_double("THIRD"), 1.0 / 3.0);  // shortest round-trip digits
  EXPECT_EQ(r.header.get_string("NAME"), "it's a name");
  EXPECT_EQ(r.header.find("COUNT")->comment, "an int");
  ASSERT_EQ(r.header.history().size(), 1u);
  EXPECT_EQ(r.header.history()[0], "made by a test");
  // Structural cards are not user keywords.
  for (const char* k : {"SIMPLE", "BITPIX", "NAXIS", "NAXIS1", "EXTEND", "CHECKSUM", "DATASUM"})
    EXPECT_FALSE(r.header.contains(k)) << k;
  // Standard provenance and convention cards.
  EXPECT_EQ(r.header.get_string("ORIGIN"), "anacald");
  EXPECT_EQ(r.header.get_string("XAXIS"), "column");
  EXPECT_EQ(r.header.get_string("YAXIS"), "row");
  EXPECT_EQ(r.header.get_string("SHEARCON"), std::string(core::kShearConvention));  // long string
  EXPECT_EQ(r.header.get_string("PIXCONV"), std::string(core::kPixelConvention));
  EXPECT_TRUE(r.header.contains("ANACALV"));
  EXPECT_TRUE(r.header.contains("GITSHA"));
  EXPECT_EQ(r.header.get_string("DATE")->size(), 19u);  // YYYY-MM-DDThh:mm:ss
  EXPECT_TRUE(r.header.comments().empty());             // CFITSIO's boilerplate is dropped
}

TEST(FitsImage, ChecksumsAreWrittenAndValid) {
  TempDir dir;
  const auto path = dir.file("sum.fits");
  write_image(path, ramp(16, 9), Header{});
  fitsfile* f = nullptr;
  int status = 0;
  fits_open_diskfile(&f, path.c_str(), READONLY, &status);
  ASSERT_EQ(status, 0);
  int dataok = 0, hduok = 0;
  fits_verify_chksum(f, &dataok, &hduok, &status);
  fits_close_file(f, &status);
  ASSERT_EQ(status, 0);
  EXPECT_EQ(dataok, 1);
  EXPECT_EQ(hduok, 1);
}

TEST(FitsImage, Float32RoundTripRoundsToFloat) {
  TempDir dir;
  const auto path = dir.file("f32.fits");
  const auto im = ramp(6, 4);
  ImageWriteOptions opt;
  opt.pixel_type = PixelType::kFloat32;
  opt.extname = "SCI";
  write_image(path, im, Header{}, opt);
  const auto r = read_image(path);
  EXPECT_EQ(r.bitpix, -32);
  EXPECT_EQ(r.extname, "SCI");
  for (std::size_t i = 0; i < im.size(); ++i)
    EXPECT_EQ(r.pixels.values()[i], static_cast<double>(static_cast<float>(im.values()[i])));
  EXPECT_FALSE(r.header.contains("EXTNAME"));
}

TEST(FitsImage, Float32OverflowIsAnError) {
  TempDir dir;
  core::ImageD im(2, 2, 1.0);
  im(1, 1) = 1e300;
  ImageWriteOptions opt;
  opt.pixel_type = PixelType::kFloat32;
  const auto path = dir.file("big.fits");
  expect_error([&] { write_image(path, im, Header{}, opt); }, ErrorCode::kInvalidArgument, {path, "float32"});
  EXPECT_TRUE(dir.entries().empty());
}

// Integer images written with raw CFITSIO: stored values plus BSCALE/BZERO keywords; the reader
// must return stored * BSCALE + BZERO.
struct IntCase {
  const char* label;
  int bitpix;
  int datatype;  // CFITSIO type of the stored values we pass
  double bscale, bzero;
  std::vector<long long> stored;
};

class IntegerBitpix : public ::testing::TestWithParam<IntCase> {};

TEST_P(IntegerBitpix, AppliesScaling) {
  const IntCase& c = GetParam();
  TempDir dir;
  const auto path = dir.file(std::string(c.label) + ".fits");
  const long nx = 3, ny = static_cast<long>(c.stored.size()) / 3;
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    long naxes[2] = {nx, ny};
    fits_create_img(f, c.bitpix, 2, naxes, st);
    if (c.bscale != 1.0 || c.bzero != 0.0) {
      fits_write_key_dbl(f, "BSCALE", c.bscale, -15, "", st);
      fits_write_key_dbl(f, "BZERO", c.bzero, -15, "", st);
    }
    fits_write_key_str(f, "TELESCOP", "test", "", st);
    fits_set_bscale(f, 1.0, 0.0, st);  // write the stored values verbatim
    std::vector<LONGLONG> v(c.stored.begin(), c.stored.end());
    fits_write_img(f, TLONGLONG, 1, static_cast<LONGLONG>(v.size()), v.data(), st);
  });
  const auto r = read_image(path);
  EXPECT_EQ(r.bitpix, c.bitpix);
  ASSERT_EQ(r.pixels.nx(), nx);
  ASSERT_EQ(r.pixels.ny(), ny);
  for (std::size_t i = 0; i < c.stored.size(); ++i)
    EXPECT_DOUBLE_EQ(r.pixels.values()[i], static_cast<double>(c.stored[i]) * c.bscale + c.bzero) << i;
  EXPECT_FALSE(r.header.contains("BSCALE"));
  EXPECT_FALSE(r.header.contains("BZERO"));
  EXPECT_EQ(r.header.get_string("TELESCOP"), "test");
}

INSTANTIATE_TEST_SUITE_P(
    AllIntegerTypes, IntegerBitpix,
    ::testing::Values(IntCase{"u8", BYTE_IMG, TBYTE, 1.0, 0.0, {0, 1, 2, 127, 128, 255}},
                      IntCase{"s8_bzero", BYTE_IMG, TBYTE, 1.0, -128.0, {0, 1, 127, 128, 200, 255}},
                      IntCase{"i16", SHORT_IMG, TSHORT, 1.0, 0.0, {-32768, -1, 0, 1, 1000, 32767}},
                      IntCase{"u16_bzero32768", SHORT_IMG, TSHORT, 1.0, 32768.0, {-32768, -1, 0, 1, 100, 32767}},
                      IntCase{"i16_bscale0p5", SHORT_IMG, TSHORT, 0.5, 10.0, {-7, -1, 0, 1, 3, 32767}},
                      IntCase{"i32", LONG_IMG, TINT, 1.0, 0.0, {-2147483648LL, -5, 0, 7, 65536, 2147483647LL}},
                      IntCase{"i32_bscale", LONG_IMG, TINT, 2.5, -1.0, {-100, -5, 0, 7, 65536, 1 << 30}},
                      IntCase{"i64", LONGLONG_IMG, TLONGLONG, 1.0, 0.0,
                              {-(1LL << 52), -3, 0, 3, (1LL << 40) + 3, 1LL << 52}}),
    [](const auto& info) { return std::string(info.param.label); });

TEST(FitsImage, RawFloat32AndFloat64Files) {
  TempDir dir;
  for (int bitpix : {FLOAT_IMG, DOUBLE_IMG}) {
    const auto path = dir.file("raw" + std::to_string(-bitpix) + ".fits");
    write_raw_fits(path, [&](fitsfile* f, int* st) {
      long naxes[2] = {2, 3};
      fits_create_img(f, bitpix, 2, naxes, st);
      double v[6] = {0.5, -1.25, 3e10, -4e-20, 0.0, 123.0};
      fits_write_img(f, TDOUBLE, 1, 6, v, st);
    });
    const auto r = read_image(path);
    EXPECT_EQ(r.bitpix, bitpix);
    EXPECT_EQ(r.pixels(0, 1), -1.25);
    EXPECT_EQ(r.pixels(2, 1), 123.0);
    EXPECT_EQ(r.pixels(1, 0), bitpix == FLOAT_IMG ? static_cast<double>(3e10f) : 3e10);
  }
}

TEST(FitsImage, BlankPixelsAreNonFinite) {
  TempDir dir;
  const auto path = dir.file("blank.fits");
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    long naxes[2] = {2, 2};
    fits_create_img(f, SHORT_IMG, 2, naxes, st);
    fits_write_key_lng(f, "BLANK", -999, "", st);
    short v[4] = {1, -999, 3, -999};
    fits_write_img(f, TSHORT, 1, 4, v, st);
  });
  expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "2 of 4 pixels"});
  ImageReadOptions opt;
  opt.allow_nonfinite = true;
  const auto r = read_image(path, opt);
  EXPECT_EQ(r.pixels(0, 0), 1.0);
  EXPECT_TRUE(std::isnan(r.pixels(0, 1)));
}

// A file with an empty primary, two image extensions and a table.
std::string write_multi_hdu(const TempDir& dir) {
  const auto path = dir.file("multi.fits");
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    fits_create_img(f, BYTE_IMG, 0, nullptr, st);
    long naxes[2] = {4, 3};
    std::vector<double> sci(12, 1.5), wht(12, 7.0);
    fits_create_img(f, FLOAT_IMG, 2, naxes, st);
    fits_write_key_str(f, "EXTNAME", "SCI", "", st);
    fits_write_img(f, TDOUBLE, 1, 12, sci.data(), st);
    long naxes_w[2] = {2, 6};
    fits_create_img(f, DOUBLE_IMG, 2, naxes_w, st);
    fits_write_key_str(f, "EXTNAME", "Wht", "", st);
    fits_write_key_dbl(f, "GAIN", 2.0, -15, "", st);
    fits_write_img(f, TDOUBLE, 1, 12, wht.data(), st);
    char* ttype[] = {const_cast<char*>("A")};
    char* tform[] = {const_cast<char*>("D")};
    fits_create_tbl(f, BINARY_TBL, 0, 1, ttype, tform, nullptr, "TAB", st);
  });
  return path;
}

TEST(FitsImage, HduSelection) {
  TempDir dir;
  const auto path = write_multi_hdu(dir);
  const auto def = read_image(path);  // skips the empty primary
  EXPECT_EQ(def.hdu_index, 1);
  EXPECT_EQ(def.extname, "SCI");
  EXPECT_EQ(def.pixels.nx(), 4);

  ImageReadOptions opt;
  opt.hdu = HduSelector::name("wht");  // case-insensitive
  const auto w = read_image(path, opt);
  EXPECT_EQ(w.hdu_index, 2);
  EXPECT_EQ(w.extname, "Wht");
  EXPECT_EQ(w.pixels.nx(), 2);
  EXPECT_EQ(w.pixels(5, 1), 7.0);
  EXPECT_EQ(w.header.get_double("GAIN"), 2.0);

  opt.hdu = HduSelector::index(2);
  EXPECT_EQ(read_image(path, opt).extname, "Wht");
  opt.hdu = HduSelector::parse("1");
  EXPECT_EQ(read_image(path, opt).extname, "SCI");

  opt.hdu = HduSelector::index(0);
  expect_error([&] { read_image(path, opt); }, ErrorCode::kFailedPrecondition, {path, "HDU 0", "NAXIS=0"});
  opt.hdu = HduSelector::index(3);
  expect_error([&] { read_image(path, opt); }, ErrorCode::kFailedPrecondition, {path, "HDU 3", "table"});
  opt.hdu = HduSelector::index(9);
  expect_error([&] { read_image(path, opt); }, ErrorCode::kNotFound, {path, "HDU 9", "4 HDUs"});
  opt.hdu = HduSelector::name("NOPE");
  expect_error([&] { read_image(path, opt); }, ErrorCode::kNotFound, {path, "'NOPE'", "SCI"});

  EXPECT_EQ(read_header(path, HduSelector::name("TAB")).contains("TTYPE1"), false);
  EXPECT_EQ(read_header(path, HduSelector::name("wht")).get_double("GAIN"), 2.0);
}

TEST(FitsImage, HduSelectorParse) {
  EXPECT_TRUE(HduSelector::parse("").is_first_image());
  EXPECT_TRUE(HduSelector::parse("  ").is_first_image());
  ASSERT_NE(HduSelector::parse("3").as_index(), nullptr);
  EXPECT_EQ(*HduSelector::parse(" 3 ").as_index(), 3);
  ASSERT_NE(HduSelector::parse("SCI").as_name(), nullptr);
  EXPECT_EQ(*HduSelector::parse("SCI").as_name(), "SCI");
  EXPECT_EQ(*HduSelector::parse("3a").as_name(), "3a");
  expect_error([] { HduSelector::parse("-1"); }, ErrorCode::kInvalidArgument, {"-1"});
  expect_error([] { HduSelector::parse("99999999999"); }, ErrorCode::kInvalidArgument, {"99999999999"});
  EXPECT_EQ(HduSelector::index(2).describe(), "HDU 2");
  EXPECT_EQ(HduSelector::name("SCI").describe(), "HDU 'SCI'");
  EXPECT_EQ(HduSelector::first_image().describe(), "first image HDU");
}

TEST(FitsImage, CompressedImageBehindEmptyPrimary) {
  TempDir dir;
  const auto path = dir.file("rice.fits");
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    fits_set_compression_type(f, RICE_1, st);
    long naxes[2] = {20, 10};
    fits_create_img(f, LONG_IMG, 2, naxes, st);
    std::vector<int> v(200);
    for (int i = 0; i < 200; ++i) v[static_cast<std::size_t>(i)] = i * 3 - 100;
    fits_write_img(f, TINT, 1, 200, v.data(), st);
  });
  const auto r = read_image(path);
  EXPECT_EQ(r.hdu_index, 1);
  EXPECT_EQ(r.bitpix, 32);
  ASSERT_EQ(r.pixels.nx(), 20);
  EXPECT_EQ(r.pixels(9, 19), 199 * 3 - 100);
  EXPECT_FALSE(r.header.contains("ZIMAGE"));
  EXPECT_FALSE(r.header.contains("ZBITPIX"));
}

TEST(Header, TypesAndErrors) {
  Header h;
  h.set("a", 1.5);
  h.set("B", 2);
  h.set("C", true);
  h.set("D", "text");
  h.set("A", 2.5, "replaced");  // case-insensitive replace keeps one card
  ASSERT_EQ(h.cards().size(), 4u);
  EXPECT_EQ(h.cards()[0].key, "A");
  EXPECT_EQ(h.get_double("a"), 2.5);
  EXPECT_EQ(h.get_double("B"), 2.0);  // integers convert to double
  EXPECT_EQ(h.get_int("B"), 2);
  EXPECT_EQ(h.get_bool("C"), true);
  EXPECT_EQ(h.get_string("D"), "text");
  EXPECT_EQ(h.get_double("MISSING"), std::nullopt);
  expect_error([&] { (void)h.get_int("A"); }, ErrorCode::kInvalidArgument, {"A"});
  expect_error([&] { (void)h.get_double("D"); }, ErrorCode::kInvalidArgument, {"D"});
  expect_error([&] { (void)h.get_bool("B"); }, ErrorCode::kInvalidArgument, {"B"});
  expect_error([&] { (void)h.get_string("C"); }, ErrorCode::kInvalidArgument, {"C"});
  expect_error([&] { h.set("HISTORY", "x"); }, ErrorCode::kInvalidArgument, {"HISTORY"});
  expect_error([&] { h.set(" ", "x"); }, ErrorCode::kInvalidArgument, {"empty"});
}

TEST(Header, HierarchLongStringsAndCommentary) {
  TempDir dir;
  const auto path = dir.file("keys.fits");
  Header h;
  h.set("LONGNAME_KEY", 12, "hierarch int");
  h.set("PSF.SIGMA", 0.25);
  h.set("IMGFILE", std::string(150, 'x') + "/end", "a long string");
  h.set("EMPTY", "");
  h.set("NEG", -7);
  h.set("FALSEKEY", false);
  h.set("TINY", 1.25e-300);
  h.add_comment("a comment line");
  h.add_history("first");
  h.add_history("second");
  write_image(path, core::ImageD(2, 2, 1.0), h);
  const auto r = read_header(path);
  EXPECT_EQ(r.get_int("LONGNAME_KEY"), 12);
  EXPECT_EQ(r.find("LONGNAME_KEY")->comment, "hierarch int");
  EXPECT_EQ(r.get_double("PSF.SIGMA"), 0.25);
  EXPECT_EQ(r.get_string("IMGFILE"), std::string(150, 'x') + "/end");
  EXPECT_EQ(r.get_string("EMPTY"), "");
  EXPECT_EQ(r.get_int("NEG"), -7);
  EXPECT_EQ(r.get_bool("FALSEKEY"), false);
  EXPECT_EQ(r.get_double("TINY"), 1.25e-300);
  ASSERT_EQ(r.comments().size(), 1u);
  EXPECT_EQ(r.comments()[0], "a comment line");
  ASSERT_EQ(r.history().size(), 2u);
  EXPECT_EQ(r.history()[1], "second");
  if (testing::fitsverify_available()) testing::expect_fitsverify_ok(path);
}

TEST(Header, BadCardsAreRejectedWithoutOutput) {
  TempDir dir;
  const auto path = dir.file("bad.fits");
  const core::ImageD im(2, 2, 1.0);
  Header h1;
  h1.set("BITPIX", 16);
  expect_error([&] { write_image(path, im, h1); }, ErrorCode::kInvalidArgument, {path, "BITPIX"});
  Header h2;
  h2.set("NOTFIN", std::numeric_limits<double>::infinity());
  expect_error([&] { write_image(path, im, h2); }, ErrorCode::kInvalidArgument, {path, "NOTFIN"});
  Header h3;
  h3.set("LONGER_THAN_8", std::string(100, 'y'));
  expect_error([&] { write_image(path, im, h3); }, ErrorCode::kInvalidArgument, {path, "LONGER_THAN_8"});
  Header h4;
  h4.set("UTF", "caf\xc3\xa9");
  expect_error([&] { write_image(path, im, h4); }, ErrorCode::kInvalidArgument, {path, "UTF"});
  EXPECT_TRUE(dir.entries().empty());
}

TEST(ReferenceFiles, GalsimPsfStamp) {
  const std::string path = ANACAL_REFERENCE_DIR "/galsim/stamps/psf_auto_centered.fits";
  std::ifstream mf(ANACAL_REFERENCE_DIR "/galsim/manifest.json");
  ASSERT_TRUE(mf) << "reference manifest missing";
  const auto manifest = nlohmann::json::parse(mf);
  nlohmann::json entry;
  for (const auto& e : manifest["psf"])
    if (e["file"] == "stamps/psf_auto_centered.fits") entry = e;
  ASSERT_FALSE(entry.is_null());

  const auto r = read_image(path);
  EXPECT_EQ(r.bitpix, -64);
  ASSERT_EQ(r.pixels.nx(), 64);
  ASSERT_EQ(r.pixels.ny(), 64);
  EXPECT_EQ(entry["nx"].get<int>(), 64);
  EXPECT_EQ(r.header.get_double("BETA"), 2.5);
  EXPECT_EQ(r.header.get_double("FWHM"), 0.8);
  EXPECT_EQ(r.header.get_string("PROFILE"), "moffat");
  double sum = 0, peak = 0, cx = 0;
  for (std::int64_t y = 0; y < 64; ++y)
    for (std::int64_t x = 0; x < 64; ++x) {
      const double v = r.pixels(y, x);
      sum += v;
      cx += v * static_cast<double>(x);
      peak = std::max(peak, v);
    }
  EXPECT_NEAR(sum, entry["moments"]["sum"].get<double>(), 1e-14);
  EXPECT_NEAR(sum, 0.9990158358853631, 1e-14);
  EXPECT_NEAR(cx / sum, entry["moments"]["cx"].get<double>(), 1e-12);
  EXPECT_NEAR(peak, 0.03364742706005294, 1e-15);  // astropy's max of the same file
  EXPECT_FALSE(r.header.contains("PIXSCALE"));  // the stamp only has SCALE
}

TEST(ReferenceFiles, FpfsSimulatedImage) {
  const std::string path = ANACAL_REFERENCE_DIR "/fpfs/isolated_exp/image.fits";
  const auto r = read_image(path);
  EXPECT_EQ(r.pixels.nx(), 1024);
  EXPECT_EQ(r.pixels.ny(), 1024);
  EXPECT_EQ(r.header.get_double("PIXSCALE"), 0.2);
  EXPECT_EQ(r.header.get_double("MAGZERO"), 30.0);
  EXPECT_EQ(r.header.get_int("SEEDGAL"), 20261201);
  double sum = 0;
  for (double v : r.pixels.values()) sum += v;
  EXPECT_NEAR(sum, 279379.7174337244, 1e-6);  // astropy's sum of the same file
}

TEST(FileNames, AreTakenLiterally) {
  TempDir dir;
  // CFITSIO's extended syntax would read "!" as clobber and "[1]" as an HDU; here they are
  // ordinary characters of the name.
  for (const std::string name : {"!bang.fits", "odd[1].fits", "with space.fits", "x.fits[compress]"}) {
    const auto path = dir.file(name);
    write_image(path, ramp(3, 3), Header{});
    EXPECT_TRUE(std::filesystem::exists(path)) << name;
    EXPECT_EQ(read_image(path).pixels(2, 2), ramp(3, 3)(2, 2)) << name;
  }
  EXPECT_EQ(dir.entries().size(), 4u);
}

TEST(Version, CfitsioVersionString) {
  EXPECT_EQ(cfitsio_version(), std::to_string(CFITSIO_MAJOR) + "." + std::to_string(CFITSIO_MINOR) + "." +
                                   std::to_string(CFITSIO_MICRO));
}

}  // namespace
}  // namespace anacal::io
