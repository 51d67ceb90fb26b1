// Write-then-rename semantics shared by every writer.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "anacal/io/atomic_file.h"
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

TEST(AtomicOutput, TempFileIsHiddenInSameDirectoryAndRemovedWithoutCommit) {
  TempDir dir;
  const auto final_path = dir.file("out.fits");
  std::string temp;
  {
    AtomicOutput out(final_path, false);
    temp = out.temp_path();
    EXPECT_EQ(out.final_path(), final_path);
    EXPECT_EQ(temp.rfind(dir.file(".out.fits.tmp."), 0), 0u) << temp;
    write_bytes(temp, "partial");
  }
  EXPECT_FALSE(std::filesystem::exists(temp));
  EXPECT_FALSE(std::filesystem::exists(final_path));
  EXPECT_TRUE(dir.entries().empty());
}

TEST(AtomicOutput, CommitRenamesAndRespectsOverwrite) {
  TempDir dir;
  const auto final_path = dir.file("out.txt");
  {
    AtomicOutput out(final_path, false);
    write_bytes(out.temp_path(), "first");
    out.commit();
  }
  EXPECT_EQ(read_bytes(final_path), "first");
  expect_error([&] { AtomicOutput again(final_path, false); }, ErrorCode::kAlreadyExists, {final_path});
  {
    AtomicOutput out(final_path, true);
    write_bytes(out.temp_path(), "second");
    out.commit();
  }
  EXPECT_EQ(read_bytes(final_path), "second");
  EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(AtomicOutput, CommitRechecksWhenTheFileAppearedMeanwhile) {
  TempDir dir;
  const auto final_path = dir.file("race.txt");
  {
    AtomicOutput out(final_path, false);
    write_bytes(out.temp_path(), "mine");
    write_bytes(final_path, "theirs");  // another writer got there first
    expect_error([&] { out.commit(); }, ErrorCode::kAlreadyExists, {final_path});
  }
  EXPECT_EQ(read_bytes(final_path), "theirs");
  EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(AtomicOutput, MissingDirectory) {
  TempDir dir;
  const auto path = dir.file("missing/out.fits");
  expect_error([&] { AtomicOutput out(path, false); }, ErrorCode::kNotFound, {path, "does not exist"});
  expect_error([&] { write_image(path, core::ImageD(2, 2), Header{}); }, ErrorCode::kNotFound, {path});
}

TEST(AtomicOutput, UnwritableDirectory) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes regardless of permissions";
  TempDir dir;
  std::filesystem::create_directory(dir.file("ro"));
  ::chmod(dir.file("ro").c_str(), 0555);
  const auto path = dir.file("ro/out.fits");
  expect_error([&] { AtomicOutput out(path, false); }, ErrorCode::kPermissionDenied, {path});
}

TEST(AtomicOutput, TargetIsADirectory) {
  TempDir dir;
  std::filesystem::create_directory(dir.file("sub"));
  expect_error([&] { AtomicOutput out(dir.file("sub"), true); }, ErrorCode::kAlreadyExists, {dir.file("sub")});
}

TEST(AtomicWrite, ImageKeepsExistingFileWithoutOverwrite) {
  TempDir dir;
  const auto path = dir.file("img.fits");
  write_image(path, core::ImageD(3, 3, 1.0), Header{});
  const std::string before = read_bytes(path);
  expect_error([&] { write_image(path, core::ImageD(3, 3, 2.0), Header{}); }, ErrorCode::kAlreadyExists,
               {path});
  EXPECT_EQ(read_bytes(path), before);
  ImageWriteOptions opt;
  opt.overwrite = true;
  write_image(path, core::ImageD(3, 3, 2.0), Header{}, opt);
  EXPECT_EQ(read_image(path).pixels(1, 1), 2.0);
  EXPECT_EQ(dir.entries().size(), 1u);  // no temp files left
}

TEST(AtomicWrite, FailedWriteLeavesNothingAndKeepsOldFile) {
  TempDir dir;
  const auto path = dir.file("img.fits");
  write_image(path, core::ImageD(3, 3, 1.0), Header{});
  const std::string before = read_bytes(path);
  Header bad;
  bad.set("NAXIS", 3);  // rejected mid-write, after the temporary file was created
  ImageWriteOptions opt;
  opt.overwrite = true;
  expect_error([&] { write_image(path, core::ImageD(3, 3, 2.0), bad, opt); }, ErrorCode::kInvalidArgument,
               {path, "NAXIS"});
  EXPECT_EQ(read_bytes(path), before);
  EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(AtomicWrite, TablesAndEcsvFollowTheSameRules) {
  TempDir dir;
  Table t;
  t.add("a", std::vector<double>{1, 2});
  const auto fits = dir.file("cat.fits");
  const auto ecsv = dir.file("cat.ecsv");
  write_fits_table(fits, t);
  write_ecsv(ecsv, t);
  const std::string fits_before = read_bytes(fits), ecsv_before = read_bytes(ecsv);
  expect_error([&] { write_fits_table(fits, t); }, ErrorCode::kAlreadyExists, {fits});
  expect_error([&] { write_ecsv(ecsv, t); }, ErrorCode::kAlreadyExists, {ecsv});
  EXPECT_EQ(read_bytes(fits), fits_before);
  EXPECT_EQ(read_bytes(ecsv), ecsv_before);
  Table t2;
  t2.add("a", std::vector<double>{3, 4, 5});
  TableWriteOptions opt;
  opt.overwrite = true;
  write_fits_table(fits, t2, opt);
  write_ecsv(ecsv, t2, true);
  EXPECT_EQ(read_fits_table(fits).num_rows(), 3u);
  EXPECT_NE(read_bytes(ecsv), ecsv_before);
  EXPECT_EQ(dir.entries().size(), 2u);
}

}  // namespace
}  // namespace anacal::io
