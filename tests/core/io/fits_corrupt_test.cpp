// Bad inputs: every failure is a typed core::Error naming the file, never a crash.
#include <fitsio.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <limits>
#include <random>

#include "anacal/io/fits_image.h"
#include "anacal/io/table.h"
#include "io_test_util.h"

namespace anacal::io {
namespace {

using core::ErrorCode;
using testing::expect_error;
using testing::read_bytes;
using testing::TempDir;
using testing::write_bytes;
using testing::write_raw_fits;

core::ImageD filled(std::int64_t nx, std::int64_t ny) {
  core::ImageD im(nx, ny);
  for (std::size_t i = 0; i < im.size(); ++i) im.values()[i] = static_cast<double>(i % 97) - 40.0;
  return im;
}

TEST(CorruptInput, MissingFile) {
  TempDir dir;
  const auto path = dir.file("nope.fits");
  expect_error([&] { read_image(path); }, ErrorCode::kNotFound, {path});
  expect_error([&] { read_header(path); }, ErrorCode::kNotFound, {path});
  expect_error([&] { read_fits_table(path); }, ErrorCode::kNotFound, {path});
  const auto in_missing_dir = dir.file("no/such/dir.fits");
  expect_error([&] { read_image(in_missing_dir); }, ErrorCode::kNotFound, {in_missing_dir});
}

TEST(CorruptInput, DirectoryIsNotAFitsFile) {
  TempDir dir;
  expect_error([&] { read_image(dir.path().string()); }, ErrorCode::kInvalidArgument,
               {dir.path().string(), "directory"});
}

TEST(CorruptInput, EmptyFile) {
  TempDir dir;
  const auto path = dir.file("empty.fits");
  write_bytes(path, "");
  expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "empty"});
}

TEST(CorruptInput, RandomBytes) {
  TempDir dir;
  const auto path = dir.file("random.fits");
  std::mt19937 rng(7);
  std::string bytes(20000, '\0');
  for (auto& c : bytes) c = static_cast<char>(rng() & 0xff);
  write_bytes(path, bytes);
  expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "not a FITS file"});
}

TEST(CorruptInput, TextFile) {
  TempDir dir;
  const auto path = dir.file("notes.fits");
  write_bytes(path, "This is a text file, not FITS.\nSecond line.\n");
  expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "not a FITS file"});
}

TEST(CorruptInput, GarbageAfterValidSignature) {
  TempDir dir;
  const auto path = dir.file("garbage.fits");
  std::string bytes = "SIMPLE  =                    T";
  bytes.resize(2880 * 2, '#');
  write_bytes(path, bytes);
  expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path});
}

// Cuts a valid two-HDU file at many points: inside the primary header, the primary data, the
// extension header and the extension data. Every cut must give kDataLoss naming the file.
TEST(CorruptInput, TruncatedAtManyCutPoints) {
  TempDir dir;
  const auto good = dir.file("good.fits");
  ImageWriteOptions opt;
  opt.pixel_type = PixelType::kFloat32;
  write_image(good, filled(50, 40), Header{}, opt);  // 8000 bytes of data: the last block is padded
  const std::string bytes = read_bytes(good);
  ASSERT_EQ(bytes.size() % 2880, 0u);
  ASSERT_GT(bytes.size(), 3u * 2880);
  int checked = 0;
  for (std::size_t cut : {std::size_t{5}, std::size_t{80}, std::size_t{2879}, std::size_t{2880},
                          std::size_t{2881}, std::size_t{4000}, std::size_t{5760}, std::size_t{5761},
                          bytes.size() - 2880, bytes.size() - 1000, bytes.size() - 1}) {
    const auto path = dir.file("cut_" + std::to_string(cut) + ".fits");
    write_bytes(path, bytes.substr(0, cut));
    expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path});
    ++checked;
  }
  EXPECT_EQ(checked, 11);
  // Cutting only the final padding: the standard requires it and CFITSIO reads whole blocks.
  const std::size_t data_end = bytes.size() - (2880 - (50 * 40 * 4) % 2880) % 2880;
  ASSERT_LT(data_end, bytes.size());
  const auto unpadded = dir.file("unpadded.fits");
  write_bytes(unpadded, bytes.substr(0, data_end));
  expect_error([&] { read_image(unpadded); }, ErrorCode::kDataLoss, {unpadded, "truncated"});
}

TEST(CorruptInput, TruncatedExtension) {
  TempDir dir;
  const auto good = dir.file("ext.fits");
  write_raw_fits(good, [](fitsfile* f, int* st) {
    fits_create_img(f, BYTE_IMG, 0, nullptr, st);
    long naxes[2] = {100, 100};
    fits_create_img(f, DOUBLE_IMG, 2, naxes, st);
    fits_write_key_str(f, "EXTNAME", "SCI", "", st);
    std::vector<double> v(10000, 2.0);
    fits_write_img(f, TDOUBLE, 1, 10000, v.data(), st);
  });
  const std::string bytes = read_bytes(good);
  for (std::size_t cut : {std::size_t{2880 + 100}, std::size_t{2 * 2880 + 10}, bytes.size() / 2}) {
    const auto path = dir.file("ext_cut_" + std::to_string(cut) + ".fits");
    write_bytes(path, bytes.substr(0, cut));
    expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path});
    ImageReadOptions opt;
    opt.hdu = HduSelector::name("SCI");
    expect_error([&] { read_image(path, opt); }, ErrorCode::kDataLoss, {path});
  }
}

TEST(CorruptInput, ThreeDimensionalImage) {
  TempDir dir;
  const auto path = dir.file("cube.fits");
  write_raw_fits(path, [](fitsfile* f, int* st) {
    long naxes[3] = {4, 5, 3};
    fits_create_img(f, FLOAT_IMG, 3, naxes, st);
    std::vector<float> v(60, 1.0f);
    fits_write_img(f, TFLOAT, 1, 60, v.data(), st);
  });
  expect_error([&] { read_image(path); }, ErrorCode::kFailedPrecondition, {path, "NAXIS=3", "no 2-D image"});
  ImageReadOptions opt;
  opt.hdu = HduSelector::index(0);
  expect_error([&] { read_image(path, opt); }, ErrorCode::kFailedPrecondition, {path, "NAXIS=3"});
}

TEST(CorruptInput, OneDimensionalImage) {
  TempDir dir;
  const auto path = dir.file("line.fits");
  write_raw_fits(path, [](fitsfile* f, int* st) {
    long naxes[1] = {10};
    fits_create_img(f, SHORT_IMG, 1, naxes, st);
    std::vector<short> v(10, 1);
    fits_write_img(f, TSHORT, 1, 10, v.data(), st);
  });
  expect_error([&] { read_image(path); }, ErrorCode::kFailedPrecondition, {path, "NAXIS=1"});
}

TEST(CorruptInput, TableOnlyFile) {
  TempDir dir;
  const auto path = dir.file("table.fits");
  write_raw_fits(path, [](fitsfile* f, int* st) {
    fits_create_img(f, BYTE_IMG, 0, nullptr, st);
    char* ttype[] = {const_cast<char*>("X")};
    char* tform[] = {const_cast<char*>("E")};
    fits_create_tbl(f, BINARY_TBL, 3, 1, ttype, tform, nullptr, "CATALOG", st);
  });
  expect_error([&] { read_image(path); }, ErrorCode::kFailedPrecondition,
               {path, "no 2-D image", "NAXIS=0", "binary table"});
}

TEST(CorruptInput, NanAndInfPixelsAreCounted) {
  TempDir dir;
  const auto path = dir.file("nan.fits");
  auto im = filled(10, 10);
  im(0, 0) = std::numeric_limits<double>::quiet_NaN();
  im(3, 4) = std::numeric_limits<double>::infinity();
  im(9, 9) = -std::numeric_limits<double>::infinity();
  write_image(path, im, Header{});  // writing non-finite pixels is allowed
  expect_error([&] { read_image(path); }, ErrorCode::kInvalidArgument, {path, "3 of 100", "NaN"});
  ImageReadOptions opt;
  opt.allow_nonfinite = true;
  const auto r = read_image(path, opt);
  EXPECT_TRUE(std::isnan(r.pixels(0, 0)));
  EXPECT_TRUE(std::isinf(r.pixels(3, 4)));
  EXPECT_EQ(r.pixels(5, 5), im(5, 5));
}

TEST(CorruptInput, MorePixelsThanTheLimit) {
  TempDir dir;
  const auto path = dir.file("large.fits");
  write_image(path, filled(40, 30), Header{});
  ImageReadOptions opt;
  opt.max_pixels = 1199;
  expect_error([&] { read_image(path, opt); }, ErrorCode::kResourceExhausted, {path, "1200", "1199"});
  opt.max_pixels = 1200;
  EXPECT_EQ(read_image(path, opt).pixels.size(), 1200u);
}

TEST(CorruptInput, HugeDeclaredImageFailsBeforeAllocating) {
  // A header claiming 10^6 x 10^6 pixels with no data: the limit check comes first, and with
  // the limit lifted, the truncation check refuses before any allocation.
  TempDir dir;
  const auto path = dir.file("claims.fits");
  write_raw_fits(path, [](fitsfile* f, int* st) {
    long naxes[2] = {1, 1};
    fits_create_img(f, DOUBLE_IMG, 2, naxes, st);
    double v = 1.0;
    fits_write_img(f, TDOUBLE, 1, 1, &v, st);
  });
  std::string bytes = read_bytes(path);
  const auto patch = [&](const std::string& key, const std::string& value) {
    const auto at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    std::string card = key;
    card.resize(8, ' ');
    card += "= ";
    std::string v = value;
    card += std::string(20 - v.size(), ' ') + v;
    card.resize(80, ' ');
    bytes.replace(at, 80, card);
  };
  patch("NAXIS1", "1000000");
  patch("NAXIS2", "1000000");
  write_bytes(path, bytes);
  expect_error([&] { read_image(path); }, ErrorCode::kResourceExhausted, {path});
  ImageReadOptions opt;
  opt.max_pixels = std::numeric_limits<std::int64_t>::max();
  expect_error([&] { read_image(path, opt); }, ErrorCode::kDataLoss, {path, "truncated"});
}

TEST(CorruptInput, UnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads files regardless of permissions";
  TempDir dir;
  const auto path = dir.file("secret.fits");
  write_image(path, filled(2, 2), Header{});
  ::chmod(path.c_str(), 0);
  expect_error([&] { read_image(path); }, ErrorCode::kPermissionDenied, {path});
}

// CFITSIO 4.2.0 takes TFIELDS above 999, or leaves it unset after a malformed mandatory card,
// without an error and allocates and initialises that many column structures while opening the
// HDU (found by fuzz_fits_image). A table in front of the image must not be opened then.
TEST(CorruptInput, TableWithTooManyColumnsIsRefusedBeforeCfitsioOpensIt) {
  TempDir dir;
  const auto path = dir.file("tfields.fits");
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    fits_create_img(f, 8, 0, nullptr, st);
    char ttype[] = "X", tform[] = "1E";
    char* ttypes[] = {ttype};
    char* tforms[] = {tform};
    fits_create_tbl(f, BINARY_TBL, 0, 1, ttypes, tforms, nullptr, "CAT", st);
    long naxes[2] = {4, 4};
    fits_create_img(f, FLOAT_IMG, 2, naxes, st);
    std::vector<float> v(16, 1.0f);
    fits_write_img(f, TFLOAT, 1, 16, v.data(), st);
  });
  EXPECT_EQ(read_image(path).hdu_index, 2);
  const std::string good = read_bytes(path);
  const std::size_t at = good.find("TFIELDS =");
  ASSERT_NE(at, std::string::npos);
  for (const char* value : {"1000", "2000000000", "-1", "'many'"}) {
    SCOPED_TRACE(value);
    std::string card = std::string("TFIELDS = ") + value;
    card.resize(80, ' ');
    std::string bytes = good;
    bytes.replace(at, 80, card);
    write_bytes(path, bytes);
    expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "HDU 1", "TFIELDS"});
  }
  // A garbage GCOUNT card leaves TFIELDS unset in CFITSIO (the case the fuzzer found).
  const std::size_t gcount = good.find("GCOUNT  =");
  ASSERT_NE(gcount, std::string::npos);
  std::string bytes = good;
  bytes.replace(gcount, 80, std::string(80, '\xff'));
  write_bytes(path, bytes);
  expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "HDU 1", "GCOUNT"});
}

// CFITSIO 4.2.0 copies a TTYPEn value with strcpy into 70 bytes: an unquoted 70-character value
// (or a name ended by '=' before column 9) aborted the process in glibc's fortify check (found by
// fuzz_fits_image). Column keywords must have the standard form.
TEST(CorruptInput, OverlongColumnNameIsRefusedBeforeCfitsioOpensTheTable) {
  TempDir dir;
  const auto path = dir.file("ttype.fits");
  write_raw_fits(path, [&](fitsfile* f, int* st) {
    fits_create_img(f, 8, 0, nullptr, st);
    char ttype[] = "X", tform[] = "1E";
    char* ttypes[] = {ttype};
    char* tforms[] = {tform};
    fits_create_tbl(f, BINARY_TBL, 0, 1, ttypes, tforms, nullptr, "CAT", st);
    long naxes[2] = {4, 4};
    fits_create_img(f, FLOAT_IMG, 2, naxes, st);
    std::vector<float> v(16, 1.0f);
    fits_write_img(f, TFLOAT, 1, 16, v.data(), st);
  });
  const std::string good = read_bytes(path);
  const std::size_t at = good.find("TTYPE1  =");
  ASSERT_NE(at, std::string::npos);
  for (const std::string card : {"TTYPE1  = " + std::string(70, 'A'), "TTYPE1='" + std::string(71, 'B') + "'",
                                 std::string("TFORM1  = 1E")}) {
    SCOPED_TRACE(card);
    std::string bytes = good;
    const std::size_t where = card.compare(0, 5, "TFORM") == 0 ? good.find("TFORM1  =") : at;
    bytes.replace(where, 80, card + std::string(80 - card.size(), ' '));
    write_bytes(path, bytes);
    expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "HDU 1", "corrupt table header"});
  }
  // The same without an END card (the file cut after it): CFITSIO parses the cards anyway.
  std::string bytes = good;
  bytes.replace(at, 80, "TTYPE1  = " + std::string(70, 'A'));
  bytes.resize(at + 80 * 3);
  write_bytes(path, bytes);
  expect_error([&] { read_image(path); }, ErrorCode::kDataLoss, {path, "HDU 1", "corrupt table header"});
}

}  // namespace
}  // namespace anacal::io
