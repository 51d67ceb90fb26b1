// Inputs are regular files, checked on the opened descriptor, and reads (the provenance checksums)
// are bounded by the size at open and cancellable (issue 12: `measure` hung for ever on /dev/zero
// and on a FIFO as the image: the checksum read /dev/zero without end, and opening a FIFO blocked).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stop_token>
#include <string>

#include "anacal/core/error.h"
#include "anacal/core/input_file.h"
#include "anacal/core/sha256.h"
#include "temp_dir.h"

namespace anacal::core {
namespace {

// A fresh directory per test (tests/support/temp_dir.h).
using anacal::testing::TempDir;

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

template <class Fn>
void expect_error(Fn&& fn, ErrorCode code, const std::string& part) {
  try {
    fn();
    ADD_FAILURE() << "expected an error with code " << to_string(code);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(InputFile, AFifoIsRefusedWithoutBlockingOnOpen) {
  TempDir dir;
  const std::string fifo = dir.file("image.fits");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_error([&] { InputFile f(fifo, "image"); }, ErrorCode::kInvalidArgument, "FIFO");
  expect_error([&] { (void)sha256_file_hex(fifo); }, ErrorCode::kInvalidArgument, fifo);
}

TEST(InputFile, DevicesAndDirectoriesAreRefused) {
  expect_error([] { (void)sha256_file_hex("/dev/zero"); }, ErrorCode::kInvalidArgument, "character device");
  expect_error([] { InputFile f("/tmp"); }, ErrorCode::kInvalidArgument, "directory");
  expect_error([] { InputFile f("/nonexistent/anacal/x.fits"); }, ErrorCode::kNotFound, "/nonexistent/anacal/x.fits");
  expect_error([] { InputFile f(std::string(5000, 'a')); }, ErrorCode::kInvalidArgument, "bad path");
}

TEST(InputFile, ReadsStopAtTheSizeAtOpenAndATruncationIsDataLoss) {
  TempDir dir;
  const std::string path = dir.file("grow.bin");
  write_file(path, "0123456789");
  InputFile f(path);
  EXPECT_EQ(f.size(), 10);
  std::ofstream(path, std::ios::binary | std::ios::app) << "appended later";
  EXPECT_EQ(sha256_hex(f), sha256_hex(std::string_view("0123456789")));

  InputFile g(path);
  ASSERT_EQ(::truncate(path.c_str(), 3), 0);
  expect_error([&] { (void)sha256_hex(g); }, ErrorCode::kDataLoss, "truncated");
}

TEST(InputFile, StartsWithPeeksWithoutMovingThePosition) {
  TempDir dir;
  const std::string path = dir.file("a.fits");
  write_file(path, "SIMPLE  = T");
  InputFile f(path);
  EXPECT_TRUE(f.starts_with("SIMPLE  ="));
  EXPECT_FALSE(f.starts_with("XTENSION"));
  EXPECT_FALSE(f.starts_with(std::string(40, 'S')));
  EXPECT_EQ(sha256_hex(f), sha256_hex(std::string_view("SIMPLE  = T")));
}

TEST(InputFile, ARequestedStopCancelsTheChecksum) {
  TempDir dir;
  const std::string path = dir.file("data.bin");
  write_file(path, std::string(3 << 20, 'x'));
  InputFile f(path);
  std::stop_source stop;
  stop.request_stop();
  expect_error([&] { (void)sha256_hex(f, stop.get_token()); }, ErrorCode::kCancelled, "cancelled");
}

}  // namespace
}  // namespace anacal::core
