// Catalogues: FITS BINTABLE round trips of every column type, ECSV content, validation.
#include <fitsio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "anacal/core/version.h"
#include "anacal/io/table.h"
#include "io_test_util.h"

namespace anacal::io {
namespace {

using core::ErrorCode;
using testing::expect_error;
using testing::read_bytes;
using testing::TempDir;
using testing::write_raw_fits;

Table sample_table(std::size_t rows) {
  std::vector<double> x(rows), e1(rows);
  std::vector<float> m00(rows);
  std::vector<std::int32_t> flags(rows);
  std::vector<std::int64_t> id(rows);
  std::vector<bool> peak(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    x[i] = 0.1 * static_cast<double>(i) + 1.0 / 3.0;
    e1[i] = std::sin(static_cast<double>(i)) * 1e-3;
    m00[i] = static_cast<float>(i) * 0.25f + 1e-7f;
    flags[i] = static_cast<std::int32_t>(i % 7) - 3;
    id[i] = (std::int64_t{1} << 40) + static_cast<std::int64_t>(i);
    peak[i] = i % 3 == 0;
  }
  Table t;
  t.add("x", std::move(x), "pix", "column position");
  t.add("fpfs_e1", std::move(e1), "", "FPFS ellipticity, component 1");
  t.add("fpfs_m00", std::move(m00), "arcsec-2", "flux mode");
  t.add("mask_value", std::move(flags));
  t.add("id", std::move(id));
  t.add("is_peak", std::move(peak));
  t.header().set("PRESET", "paper");
  t.header().set("SIGMA_SH", 0.52, "shapelet scale (arcsec)");
  t.header().set("NPIX", 64);
  t.header().set("RENOISE", true);
  t.header().set("CONFSHA", std::string(64, 'a'), "SHA-256 of the configuration");
  return t;
}

void expect_same_columns(const Table& a, const Table& b) {
  ASSERT_EQ(a.columns().size(), b.columns().size());
  ASSERT_EQ(a.num_rows(), b.num_rows());
  for (std::size_t i = 0; i < a.columns().size(); ++i) {
    const auto& ca = a.columns()[i];
    const auto& cb = b.columns()[i];
    EXPECT_EQ(ca.name, cb.name);
    EXPECT_EQ(ca.unit, cb.unit) << ca.name;
    EXPECT_EQ(ca.data.index(), cb.data.index()) << ca.name;  // same C++ type
    EXPECT_TRUE(ca.data == cb.data) << ca.name;               // bit-exact values
  }
}

TEST(FitsTable, RoundTripOfEveryColumnType) {
  TempDir dir;
  const auto path = dir.file("cat.fits");
  const Table t = sample_table(1000);
  write_fits_table(path, t);
  const Table r = read_fits_table(path);
  expect_same_columns(t, r);
  EXPECT_EQ(r.at("x").description, "column position");
  EXPECT_EQ(r.at("mask_value").description, "");
  EXPECT_EQ(r.header().get_string("PRESET"), "paper");
  EXPECT_EQ(r.header().get_double("SIGMA_SH"), 0.52);
  EXPECT_EQ(r.header().get_int("NPIX"), 64);
  EXPECT_EQ(r.header().get_bool("RENOISE"), true);
  EXPECT_EQ(r.header().get_string("CONFSHA"), std::string(64, 'a'));
  EXPECT_EQ(r.header().get_string("ORIGIN"), "anacald");
  EXPECT_EQ(r.header().get_string("XAXIS"), "column");
  EXPECT_TRUE(r.header().contains("SHEARCON"));
  EXPECT_FALSE(r.header().contains("TTYPE1"));
  EXPECT_FALSE(r.header().contains("EXTNAME"));
  EXPECT_EQ(r.as_double("is_peak")[3], 1.0);
  EXPECT_EQ(r.as_double("mask_value")[0], -3.0);
}

TEST(FitsTable, LayoutChecksumsAndFitsverify) {
  TempDir dir;
  const auto path = dir.file("cat.fits");
  write_fits_table(path, sample_table(10));
  fitsfile* f = nullptr;
  int status = 0;
  fits_open_diskfile(&f, path.c_str(), READONLY, &status);
  ASSERT_EQ(status, 0);
  int nhdu = 0;
  fits_get_num_hdus(f, &nhdu, &status);
  EXPECT_EQ(nhdu, 2);
  for (int h = 1; h <= 2; ++h) {
    int type = 0, dataok = 0, hduok = 0;
    fits_movabs_hdu(f, h, &type, &status);
    fits_verify_chksum(f, &dataok, &hduok, &status);
    EXPECT_EQ(dataok, 1) << "HDU " << h;
    EXPECT_EQ(hduok, 1) << "HDU " << h;
  }
  char extname[FLEN_VALUE], tform[FLEN_VALUE], tunit[FLEN_VALUE];
  fits_read_key(f, TSTRING, "EXTNAME", extname, nullptr, &status);
  EXPECT_STREQ(extname, "CATALOG");
  const char* expected_forms[] = {"1D", "1D", "1E", "1J", "1K", "1L"};
  for (int c = 1; c <= 6; ++c) {
    fits_read_key(f, TSTRING, ("TFORM" + std::to_string(c)).c_str(), tform, nullptr, &status);
    EXPECT_STREQ(tform, expected_forms[c - 1]) << c;
  }
  fits_read_key(f, TSTRING, "TUNIT3", tunit, nullptr, &status);
  EXPECT_STREQ(tunit, "arcsec-2");
  int st2 = 0;
  fits_read_key(f, TSTRING, "TUNIT2", tunit, nullptr, &st2);
  EXPECT_EQ(st2, KEY_NO_EXIST);  // dimensionless: no TUNIT
  fits_clear_errmsg();
  fits_close_file(f, &status);
  EXPECT_EQ(status, 0);
  if (!testing::fitsverify_available()) GTEST_SKIP() << "fitsverify not on PATH";
  testing::expect_fitsverify_ok(path);
}

TEST(FitsTable, MillionRowsInChunks) {
  TempDir dir;
  const auto path = dir.file("big.fits");
  const Table t = sample_table(1'000'000);
  write_fits_table(path, t);
  const Table r = read_fits_table(path);
  ASSERT_EQ(r.num_rows(), 1'000'000u);
  expect_same_columns(t, r);
}

TEST(FitsTable, EmptyTableAndCustomExtname) {
  TempDir dir;
  const auto path = dir.file("empty.fits");
  Table t;
  t.add("a", std::vector<double>{});
  TableWriteOptions opt;
  opt.extname = "NOSHEAR";
  write_fits_table(path, t, opt);
  const Table r = read_fits_table(path);  // no CATALOG: the first table
  EXPECT_EQ(r.num_rows(), 0u);
  EXPECT_EQ(r.columns().size(), 1u);
  EXPECT_EQ(read_fits_table(path, HduSelector::name("noshear")).columns().size(), 1u);
  expect_error([&] { read_fits_table(path, HduSelector::index(0)); }, ErrorCode::kFailedPrecondition,
               {path, "not a table"});
  expect_error([&] { read_fits_table(path, HduSelector::name("CATALOG")); }, ErrorCode::kNotFound,
               {path, "CATALOG"});
  if (testing::fitsverify_available()) testing::expect_fitsverify_ok(path);
}

TEST(FitsTable, ReadsForeignTablesWithVectorsAndScaledIntegers) {
  TempDir dir;
  const auto path = dir.file("foreign.fits");
  write_raw_fits(path, [](fitsfile* f, int* st) {
    fits_create_img(f, BYTE_IMG, 0, nullptr, st);
    char* ttype[] = {const_cast<char*>("g_cov"), const_cast<char*>("u16"), const_cast<char*>("b")};
    char* tform[] = {const_cast<char*>("4D"), const_cast<char*>("1U"), const_cast<char*>("1B")};
    char* tunit[] = {const_cast<char*>(""), const_cast<char*>("adu"), const_cast<char*>("")};
    fits_create_tbl(f, BINARY_TBL, 2, 3, ttype, tform, tunit, "OTHER", st);
    double cov[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    fits_write_col(f, TDOUBLE, 1, 1, 1, 8, cov, st);
    unsigned short u[2] = {65535, 7};
    fits_write_col(f, TUSHORT, 2, 1, 1, 2, u, st);
    unsigned char b[2] = {200, 3};
    fits_write_col(f, TBYTE, 3, 1, 1, 2, b, st);
  });
  const Table r = read_fits_table(path);
  ASSERT_EQ(r.columns().size(), 6u);
  EXPECT_EQ(r.columns()[0].name, "g_cov_0");
  EXPECT_EQ(r.as_double("g_cov_3"), (std::vector<double>{4, 8}));
  EXPECT_EQ(r.as_double("u16"), (std::vector<double>{65535, 7}));
  EXPECT_EQ(r.at("u16").unit, "adu");
  EXPECT_EQ(r.as_double("b"), (std::vector<double>{200, 3}));
}

TEST(FitsTable, StringColumnsAreRefused) {
  TempDir dir;
  const auto path = dir.file("strings.fits");
  write_raw_fits(path, [](fitsfile* f, int* st) {
    fits_create_img(f, BYTE_IMG, 0, nullptr, st);
    char* ttype[] = {const_cast<char*>("name")};
    char* tform[] = {const_cast<char*>("8A")};
    fits_create_tbl(f, BINARY_TBL, 0, 1, ttype, tform, nullptr, "CATALOG", st);
  });
  expect_error([&] { read_fits_table(path); }, ErrorCode::kFailedPrecondition, {path, "'name'", "8A"});
}

TEST(FitsTable, ImageOnlyFileHasNoTable) {
  TempDir dir;
  const auto path = dir.file("img.fits");
  write_image(path, core::ImageD(2, 2, 1.0), Header{});
  expect_error([&] { read_fits_table(path); }, ErrorCode::kFailedPrecondition, {path, "no table"});
}

TEST(FitsTable, TruncatedTable) {
  TempDir dir;
  const auto path = dir.file("cat.fits");
  write_fits_table(path, sample_table(2000));
  const std::string bytes = read_bytes(path);
  for (std::size_t cut : {std::size_t{3000}, std::size_t{2 * 2880 + 500}, bytes.size() / 2, bytes.size() - 3000}) {
    const auto cut_path = dir.file("cut" + std::to_string(cut) + ".fits");
    testing::write_bytes(cut_path, bytes.substr(0, cut));
    expect_error([&] { read_fits_table(cut_path); }, ErrorCode::kDataLoss, {cut_path});
  }
}

TEST(Table, Validation) {
  Table t;
  t.add("a", std::vector<double>{1, 2, 3});
  expect_error([&] { t.add("b", std::vector<float>{1, 2}); }, ErrorCode::kInvalidArgument, {"'b'", "2 rows"});
  expect_error([&] { t.add("A", std::vector<double>{1, 2, 3}); }, ErrorCode::kInvalidArgument, {"duplicate", "'A'"});
  expect_error([&] { t.add("", std::vector<double>{1, 2, 3}); }, ErrorCode::kInvalidArgument, {"empty"});
  expect_error([&] { (void)t.at("zz"); }, ErrorCode::kInvalidArgument, {"no column 'zz'"});
  EXPECT_EQ(t.find("A"), &t.columns()[0]);  // case-insensitive fallback
  EXPECT_EQ(t.num_rows(), 3u);

  TempDir dir;
  const auto path = dir.file("bad.fits");
  Table bad_name;
  bad_name.add("has space", std::vector<double>{1});
  expect_error([&] { write_fits_table(path, bad_name); }, ErrorCode::kInvalidArgument, {path, "has space"});
  expect_error([&] { write_ecsv(path, bad_name); }, ErrorCode::kInvalidArgument, {path, "has space"});
  Table none;
  expect_error([&] { write_fits_table(path, none); }, ErrorCode::kInvalidArgument, {path, "no columns"});
  Table ragged;
  ragged.add("a", std::vector<double>{1, 2});
  ragged.add("b", std::vector<double>{1, 2});
  std::get<std::vector<double>>(ragged.columns()[1].data).push_back(3);
  expect_error([&] { write_fits_table(path, ragged); }, ErrorCode::kInvalidArgument, {path, "'b'"});
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Ecsv, ContentAndFormatting) {
  TempDir dir;
  const auto path = dir.file("cat.ecsv");
  Table t;
  t.add("x", std::vector<double>{1.0 / 3.0, -2.5, std::numeric_limits<double>::quiet_NaN()}, "pix",
        "position: x, column");
  t.add("f", std::vector<float>{0.1f, 1e-20f, 3.0f}, "arcsec-2");
  t.add("i", std::vector<std::int32_t>{-1, 0, 2147483647});
  t.add("l", std::vector<std::int64_t>{std::int64_t{1} << 62, -5, 0});
  t.add("b", std::vector<bool>{true, false, true}, "", "it's a flag");
  t.header().set("SIGMA_SH", 0.52);
  t.header().set("TINY", 1e-5);
  t.header().set("NPIX", 64);
  t.header().set("RENOISE", false);
  t.header().set("QUOTED", "g1>0: along x, 'quoted'");
  t.header().add_history("step 1");
  write_ecsv(path, t);
  const std::string text = read_bytes(path);
  const std::string head =
      "# %ECSV 1.0\n"
      "# ---\n"
      "# datatype:\n"
      "# - {name: x, unit: 'pix', datatype: float64, description: 'position: x, column'}\n"
      "# - {name: f, unit: 'arcsec-2', datatype: float32}\n"
      "# - {name: i, datatype: int32}\n"
      "# - {name: l, datatype: int64}\n"
      "# - {name: b, datatype: bool, description: 'it''s a flag'}\n"
      "# meta: !!omap\n"
      "# - {'ORIGIN': 'anacald'}\n";
  EXPECT_EQ(text.substr(0, head.size()), head);
  // The standard cards come first, then the table's own.
  for (const std::string line : {"# - {'XAXIS': 'column'}\n", "# - {'YAXIS': 'row'}\n", "# - {'SIGMA_SH': 0.52}\n",
                                 "# - {'TINY': 1.0e-05}\n", "# - {'NPIX': 64}\n", "# - {'RENOISE': false}\n",
                                 "# - {'QUOTED': 'g1>0: along x, ''quoted'''}\n", "# - HISTORY: ['step 1']\n"})
    EXPECT_NE(text.find(line), std::string::npos) << line;
  EXPECT_NE(text.find("# - {'SHEARCON': '" + std::string(core::kShearConvention) + "'}\n"), std::string::npos);
  EXPECT_NE(text.find("# - {'DATE': '"), std::string::npos);
  const std::string tail =
      "# schema: astropy-2.0\n"
      "x f i l b\n"
      "0.33333333333333331 0.100000001 -1 4611686018427387904 True\n"
      "-2.5 9.99999968e-21 0 -5 False\n"
      "nan 3 2147483647 0 True\n";
  ASSERT_GE(text.size(), tail.size());
  EXPECT_EQ(text.substr(text.size() - tail.size()), tail);
  EXPECT_EQ(std::strtod("0.33333333333333331", nullptr), 1.0 / 3.0);  // 17 digits round-trip
  EXPECT_EQ(std::strtof("0.100000001", nullptr), 0.1f);               // 9 digits round-trip
  EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(Ecsv, StdoutTarget) {
  Table t;
  t.add("a", std::vector<std::int32_t>{7});
  ::testing::internal::CaptureStdout();
  write_ecsv("-", t);
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(out.rfind("# %ECSV 1.0\n", 0), 0u);
  EXPECT_NE(out.find("\na\n7\n"), std::string::npos) << out;
}

TEST(Ecsv, NonFiniteHeaderValueIsRefused) {
  TempDir dir;
  const auto path = dir.file("x.ecsv");
  Table t;
  t.add("a", std::vector<double>{1});
  t.header().set("BAD", std::numeric_limits<double>::infinity());
  expect_error([&] { write_ecsv(path, t); }, ErrorCode::kInvalidArgument, {path, "BAD"});
  EXPECT_TRUE(dir.entries().empty());
}

// The in-memory catalogue (what MeasureImage streams) is every byte of the file io's writers
// write, for FITS (a CFITSIO memory file) and ECSV. The DATE card and the CHECKSUM comment carry
// the second the file was written, so a pair is compared only when two disk writes around the
// memory build agree (the same second); a second tick retries.
template <typename WriteFile, typename Build>
void expect_memory_bytes_equal_file(const std::string& path, WriteFile write_file, Build build) {
  for (int attempt = 0; attempt < 5; ++attempt) {
    write_file(path);
    const std::string before = read_bytes(path);
    const std::string memory = build();
    write_file(path);
    if (read_bytes(path) != before) continue;
    EXPECT_EQ(memory.size(), before.size());
    EXPECT_TRUE(memory == before);
    return;
  }
  ADD_FAILURE() << path << ": the second ticked during every attempt";
}

TEST(InMemoryCatalogue, FitsAndEcsvBytesAreTheFileWritersBytes) {
  TempDir dir;
  for (const std::size_t rows : {std::size_t{0}, std::size_t{3}, std::size_t{20000}}) {
    const Table t = sample_table(rows);
    TableWriteOptions wo;
    wo.overwrite = true;
    expect_memory_bytes_equal_file(
        dir.file("cat.fits"), [&](const std::string& p) { write_fits_table(p, t, wo); },
        [&] { return fits_table_bytes(t, wo); });
    expect_memory_bytes_equal_file(
        dir.file("cat.ecsv"), [&](const std::string& p) { write_ecsv(p, t, true); }, [&] { return ecsv_bytes(t); });
  }
  // The same refusals as the file writers, naming the catalogue.
  Table bad;
  bad.add("has space", std::vector<double>{1.0});
  expect_error([&] { fits_table_bytes(bad, {}, "catalog.fits"); }, ErrorCode::kInvalidArgument, {"catalog.fits", "has space"});
  expect_error([&] { ecsv_bytes(bad, "catalog.ecsv"); }, ErrorCode::kInvalidArgument, {"catalog.ecsv", "has space"});
}

}  // namespace
}  // namespace anacal::io

namespace anacal::io {
namespace {

using core::ErrorCode;
using testing::expect_error;
using testing::TempDir;

// The catalogue readers: what write_ecsv writes reads back bit for bit (every type, units,
// descriptions, typed header cards), and read_catalogue picks the reader by the first bytes.
TEST(EcsvRead, RoundTripOfEveryColumnTypeAndTheHeader) {
  TempDir dir;
  Table t;
  t.add("x", std::vector<double>{1.0 / 3.0, -0.0, std::nan(""), INFINITY, 1e-300}, "pix", "column: position, 'quoted'");
  t.add("m00", std::vector<float>{1e-7f, 0.25f, -3.5f, std::nanf(""), 3.4e38f}, "arcsec-2");
  t.add("flag", std::vector<std::int32_t>{-3, 0, 7, 2147483647, -2147483647});
  t.add("id", std::vector<std::int64_t>{std::int64_t{1} << 40, -1, 0, 5, 9});
  t.add("peak", std::vector<bool>{true, false, false, true, true});
  t.header().set("PIXSCALE", 0.2);
  t.header().set("NPIX", 64);
  t.header().set("RENOISE", true);
  t.header().set("IMAGESHA", "0123");  // a quoted number stays a string
  t.header().set("PSF", "moffat: fwhm=0.8");
  t.header().add_history("measured");
  const std::string path = dir.file("cat.ecsv");
  write_ecsv(path, t);
  const Table r = read_ecsv(path);
  ASSERT_EQ(r.columns().size(), t.columns().size());
  for (std::size_t i = 0; i < t.columns().size(); ++i) {
    const Column& a = t.columns()[i];
    const Column& b = r.columns()[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.unit, b.unit);
    EXPECT_EQ(a.description, b.description);
    ASSERT_EQ(a.data.index(), b.data.index()) << a.name;
  }
  // Bit-exact, NaN included (compared as bytes).
  const auto& xd = std::get<std::vector<double>>(r.at("x").data);
  const auto& xs = std::get<std::vector<double>>(t.at("x").data);
  for (std::size_t i = 0; i < xs.size(); ++i)
    EXPECT_TRUE(std::memcmp(&xd[i], &xs[i], sizeof(double)) == 0 || (std::isnan(xd[i]) && std::isnan(xs[i]))) << i;
  const auto& fd = std::get<std::vector<float>>(r.at("m00").data);
  const auto& fs = std::get<std::vector<float>>(t.at("m00").data);
  for (std::size_t i = 0; i < fs.size(); ++i) EXPECT_TRUE(fd[i] == fs[i] || (std::isnan(fd[i]) && std::isnan(fs[i]))) << i;
  EXPECT_TRUE(r.at("flag").data == t.at("flag").data);
  EXPECT_TRUE(r.at("id").data == t.at("id").data);
  EXPECT_TRUE(r.at("peak").data == t.at("peak").data);
  EXPECT_EQ(r.header().get_double("PIXSCALE"), 0.2);
  EXPECT_EQ(r.header().get_int("NPIX"), 64);
  EXPECT_EQ(r.header().get_bool("RENOISE"), true);
  EXPECT_EQ(r.header().get_string("IMAGESHA"), "0123");
  EXPECT_EQ(r.header().get_string("PSF"), "moffat: fwhm=0.8");
  EXPECT_EQ(r.header().get_string("ORIGIN"), "anacald");
  ASSERT_EQ(r.header().history().size(), 1u);
  EXPECT_EQ(r.header().history()[0], "measured");

  // One reader for both formats; the same table from FITS and from ECSV.
  const std::string fits = dir.file("cat.fits");
  write_fits_table(fits, t);
  EXPECT_EQ(catalogue_format(fits), CatalogueFormat::kFits);
  EXPECT_EQ(catalogue_format(path), CatalogueFormat::kEcsv);
  const Table from_fits = read_catalogue(fits), from_ecsv = read_catalogue(path);
  EXPECT_TRUE(from_fits.at("id").data == from_ecsv.at("id").data);
  EXPECT_TRUE(from_fits.at("flag").data == from_ecsv.at("flag").data);
  EXPECT_EQ(read_catalogue_header(path).get_double("PIXSCALE"), 0.2);
  EXPECT_EQ(read_catalogue_header(fits).get_double("PIXSCALE"), 0.2);
}

TEST(EcsvRead, BadFilesNameTheProblem) {
  TempDir dir;
  auto write = [&](const std::string& name, const std::string& text) {
    testing::write_bytes(dir.file(name), text);
    return dir.file(name);
  };
  expect_error([&] { read_catalogue(write("a.txt", "x,y\n1,2\n")); }, ErrorCode::kInvalidArgument,
               {"a.txt", "neither a FITS nor an ECSV catalogue"});
  expect_error([&] { read_catalogue(dir.file("missing.ecsv")); }, ErrorCode::kNotFound, {"missing.ecsv"});
  const std::string head = "# %ECSV 1.0\n# ---\n# datatype:\n# - {name: a, datatype: float64}\n# - {name: b, datatype: int64}\n";
  expect_error([&] { read_ecsv(write("r.ecsv", head + "a b\n1.5 2\n3\n")); }, ErrorCode::kInvalidArgument,
               {"r.ecsv:8", "1 fields for 2 columns"});
  expect_error([&] { read_ecsv(write("n.ecsv", head + "a b\n1.5 x\n")); }, ErrorCode::kInvalidArgument,
               {"n.ecsv:7", "column 'b'", "'x'"});
  expect_error([&] { read_ecsv(write("h.ecsv", head + "b a\n1 2\n")); }, ErrorCode::kInvalidArgument,
               {"column-name line"});
  expect_error([&] {
    read_ecsv(write("s.ecsv", "# %ECSV 1.0\n# ---\n# datatype:\n# - {name: a, datatype: string}\na\nx\n"));
  }, ErrorCode::kInvalidArgument, {"column 'a'", "string"});
  // astropy writes a masked float as "": NaN; a masked integer has no value to read.
  const Table masked = read_ecsv(write("m.ecsv", head + "a b\n\"\" 2\n"));
  EXPECT_TRUE(std::isnan(masked.as_double("a")[0]));
  expect_error([&] { read_ecsv(write("mi.ecsv", head + "a b\n1 \"\"\n")); }, ErrorCode::kInvalidArgument,
               {"mi.ecsv:7", "column 'b'", "only \"\" in float columns"});
  // astropy's comma-delimited ECSV reads too.
  const Table c = read_ecsv(write("c.ecsv", "# %ECSV 1.0\n# ---\n# delimiter: ','\n# datatype:\n# - {name: a, unit: pix, datatype: float32}\n"
                                            "# - {name: b, datatype: bool}\na,b\n0.5,True\n-1,False\n"));
  EXPECT_EQ(c.at("a").unit, "pix");
  EXPECT_TRUE(c.at("b").data == ColumnData(std::vector<bool>{true, false}));
}

// Column descriptions also as TCOMMn (long ones with CONTINUE), read back in full; TCOMMn is
// not a header card of the table read back.
TEST(FitsTable, DescriptionsAsTcommCards) {
  TempDir dir;
  Table t;
  const std::string long_text(150, 'd');
  t.add("flux", std::vector<double>{1, 2}, "adu", "flux in the image units");
  t.add("e", std::vector<double>{0, 0}, "", long_text);
  t.add("ok", std::vector<bool>{true, false});
  const std::string path = dir.file("t.fits");
  write_fits_table(path, t);
  fitsfile* f = nullptr;
  int status = 0;
  fits_open_file(&f, (path + "[CATALOG]").c_str(), READONLY, &status);
  char value[FLEN_VALUE] = {0};
  fits_read_key(f, TSTRING, "TCOMM1", value, nullptr, &status);
  EXPECT_EQ(status, 0);
  EXPECT_STREQ(value, "flux in the image units");
  char tform[FLEN_VALUE] = {0};
  fits_read_key(f, TSTRING, "TFORM3", tform, nullptr, &status);
  EXPECT_STREQ(tform, "1L");
  int exists = 0;
  fits_read_key(f, TSTRING, "TCOMM3", value, nullptr, &exists);
  EXPECT_NE(exists, 0);  // no description, no card
  fits_close_file(f, &status);
  const Table r = read_fits_table(path);
  EXPECT_EQ(r.at("e").description, long_text);
  EXPECT_EQ(r.at("flux").unit, "adu");
  EXPECT_FALSE(r.header().contains("TCOMM1"));
  EXPECT_FALSE(r.header().contains("LONGSTRN"));
  EXPECT_EQ(r.at("ok").data.index(), 4u);
}

}  // namespace
}  // namespace anacal::io
