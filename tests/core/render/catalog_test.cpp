// Galaxy catalogues: CSV and FITS parsing, defaults, ignored columns and every error rule.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "anacal/core/error.h"
#include "anacal/io/table.h"
#include "anacal/render/catalog.h"

namespace anacal::render {
namespace {

std::string error_of(const std::string& csv) {
  try {
    parse_galaxy_csv(csv, "gals.csv");
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << csv;
  return {};
}

TEST(GalaxyCatalog, ParsesCsvWithDefaultsCommentsAndExtraColumns) {
  const std::string csv =
      "# a comment\r\n"
      "ID, X ,y,flux_disk,hlr_disk,e1_disk,kappa\r\n"
      "\n"
      "7, 10.5, 20.25, 100, 0.3, 0.1, 0.02\r\n"
      "8, -3, +4e1, 0, 0, 0, 0\n";
  const GalaxyCatalog cat = parse_galaxy_csv(csv, "gals.csv");
  ASSERT_EQ(cat.galaxies.size(), 2u);
  EXPECT_EQ(cat.format, "csv");
  EXPECT_EQ(cat.ignored_columns, (std::vector<std::string>{"ID", "kappa"}));
  EXPECT_EQ(cat.defaulted_columns.size(), 14u - 5u);
  const GalaxySpec& g = cat.galaxies[0];
  EXPECT_EQ(g.x, 10.5);
  EXPECT_EQ(g.y, 20.25);
  EXPECT_EQ(g.flux_disk, 100);
  EXPECT_EQ(g.hlr_disk, 0.3);
  EXPECT_EQ(g.e1_disk, 0.1);
  EXPECT_EQ(g.e2_disk, 0);
  EXPECT_EQ(g.mu, 1.0);  // default
  EXPECT_EQ(g.g1, 0.0);
  EXPECT_EQ(cat.galaxies[1].y, 40.0);
}

TEST(GalaxyCatalog, ReportsEveryBadInputWithLineAndColumn) {
  const std::string head = "x,y,flux_disk,hlr_disk,e1_disk,e2_disk,g1,g2,mu\n";
  const auto has = [](const std::string& msg, const std::string& part) {
    EXPECT_NE(msg.find(part), std::string::npos) << "message: " << msg << "\nexpected: " << part;
  };
  has(error_of("y,flux_disk\n1,2\n"), "required column 'x' is missing");
  has(error_of("x,flux_disk\n1,2\n"), "required column 'y' is missing");
  has(error_of("x,y,X\n1,2,3\n"), "duplicate column 'X'");
  has(error_of(""), "no header line");
  has(error_of(head + "1,2,3\n"), "gals.csv line 2: has 3 fields, the header has 9");
  has(error_of(head + "1,2,abc,0.3,0,0,0,0,1\n"), "line 2: column 'flux_disk': cannot parse 'abc'");
  has(error_of(head + "1,2,,0.3,0,0,0,0,1\n"), "line 2: column 'flux_disk' is empty");
  has(error_of(head + "1,2,1e999,0.3,0,0,0,0,1\n"), "out of range");
  has(error_of(head + "nan,2,1,0.3,0,0,0,0,1\n"), "x must be finite");
  has(error_of(head + "1,2,inf,0.3,0,0,0,0,1\n"), "flux_disk must be finite");
  has(error_of(head + "1,2,-1,0.3,0,0,0,0,1\n"), "flux_disk must be >= 0");
  has(error_of(head + "1,2,1,-0.3,0,0,0,0,1\n"), "hlr_disk must be >= 0");
  has(error_of(head + "1,2,1,0,0,0,0,0,1\n"), "hlr_disk must be > 0 when flux_disk > 0");
  has(error_of(head + "1,2,1,0.3,0.8,0.6,0,0,1\n"), "|e_disk| = 1 must be < 1");
  has(error_of(head + "1,2,1,0.3,0,0,0.9,0.5,1\n"), "|g| = ");
  has(error_of(head + "1,2,1,0.3,0,0,0,0,0\n"), "mu must be > 0");
  has(error_of(head + "1,2,1,0.3,0,0,0,0,-2\n"), "mu must be > 0");
  has(error_of("x,y,flux_bulge,hlr_bulge,e1_bulge\n1,2,1,0.3,1.5\n"), "|e_bulge|");
  has(error_of("x,y,flux_point\n1,2,-5\n"), "flux_point must be >= 0");
  // The first bad row is reported, not a later one.
  has(error_of(head + "1,2,1,0.3,0,0,0,0,1\n1,2,1,0.3,0,0,0,0,1\n1,2,1,0.3,0,0,0,0,-1\n"), "line 4");
}

TEST(GalaxyCatalog, ReadsFitsTablesAndFilesByContent) {
  const auto dir = std::filesystem::temp_directory_path() / ("render_catalog_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  io::Table t;
  t.add("X", std::vector<double>{1.5, 2.5});
  t.add("y", std::vector<float>{3.0f, 4.0f});
  t.add("flux_bulge", std::vector<double>{10, 0});
  t.add("hlr_bulge", std::vector<double>{0.2, 0});
  t.add("mu", std::vector<double>{1.2, 1.0});
  t.add("id", std::vector<std::int64_t>{1, 2});
  t.add("drawn", std::vector<bool>{true, true});
  const std::string fits = (dir / "truth.fits").string();
  io::write_fits_table(fits, t, {true, "CATALOG"});
  const GalaxyCatalog cat = read_galaxy_catalog(fits);
  EXPECT_EQ(cat.format, "fits");
  ASSERT_EQ(cat.galaxies.size(), 2u);
  EXPECT_EQ(cat.galaxies[0].x, 1.5);
  EXPECT_EQ(cat.galaxies[1].y, 4.0);
  EXPECT_EQ(cat.galaxies[0].flux_bulge, 10);
  EXPECT_EQ(cat.galaxies[0].mu, 1.2);
  EXPECT_EQ(cat.ignored_columns, (std::vector<std::string>{"id"}));
  // Truth catalogues: rows with drawn = 0 are skipped, even with values that would be invalid.
  io::Table truth;
  truth.add("x", std::vector<double>{1, 2, 3});
  truth.add("y", std::vector<double>{1, 2, 3});
  truth.add("mu", std::vector<double>{1.1, -3.0, 1.2});
  truth.add("drawn", std::vector<bool>{true, false, true});
  const std::string truth_fits = (dir / "truth2.fits").string();
  io::write_fits_table(truth_fits, truth, {true, "CATALOG"});
  const GalaxyCatalog t2 = read_galaxy_catalog(truth_fits);
  ASSERT_EQ(t2.galaxies.size(), 2u);
  EXPECT_EQ(t2.skipped_undrawn, 1u);
  EXPECT_EQ(t2.galaxies[1].mu, 1.2);
  EXPECT_TRUE(t2.ignored_columns.empty());
  const GalaxyCatalog t3 = parse_galaxy_csv("x,y,mu,drawn\n1,1,1,1\n2,2,-1,0\n", "t.csv");
  EXPECT_EQ(t3.galaxies.size(), 1u);
  EXPECT_EQ(t3.skipped_undrawn, 1u);
  // A FITS file with another name is recognised by its first card.
  std::filesystem::copy_file(fits, dir / "truth.dat");
  EXPECT_EQ(read_galaxy_catalog((dir / "truth.dat").string()).format, "fits");
  // Bad values in FITS are reported by row.
  io::Table bad;
  bad.add("x", std::vector<double>{1, 2});
  bad.add("y", std::vector<double>{1, 2});
  bad.add("mu", std::vector<double>{1, -1});
  const std::string bad_fits = (dir / "bad.fits").string();
  io::write_fits_table(bad_fits, bad, {true, "CATALOG"});
  try {
    read_galaxy_catalog(bad_fits);
    ADD_FAILURE() << "no error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.fits row 2: mu must be > 0"), std::string::npos) << e.what();
  }
  // CSV from a file; a missing file is kNotFound.
  const std::string csv = (dir / "g.csv").string();
  std::ofstream(csv) << "x,y\n1,2\n";
  EXPECT_EQ(read_galaxy_catalog(csv).galaxies.size(), 1u);
  try {
    read_galaxy_catalog((dir / "missing.csv").string());
    ADD_FAILURE() << "no error";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kNotFound);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace anacal::render
