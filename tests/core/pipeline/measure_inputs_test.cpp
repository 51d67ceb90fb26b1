// The inputs of measure_image (issue 12): a FITS file cut after its first HDU was measured locally
// (exit 0) but refused as an upload by anacald (exit 3); now both refuse it as truncated. FIFOs
// are refused before any read, and files that are not FITS keep the reader's own message.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "anacal/core/error.h"
#include "anacal/io/fits_image.h"
#include "anacal/pipeline/measure.h"
#include "temp_dir.h"

namespace anacal::pipeline {
namespace {

// A fresh directory per test (tests/support/temp_dir.h).
using anacal::testing::TempDir;

core::ErrorCode code_of(const std::function<void()>& f, std::string* message = nullptr) {
  try {
    f();
  } catch (const core::Error& e) {
    if (message) *message = e.what();
    return e.code();
  }
  return core::ErrorCode::kOk;
}

// A valid 128 x 128 image followed by the start of a second HDU cut off mid-header.
std::string write_truncated_two_hdu_file(const TempDir& dir) {
  const std::string path = dir.file("cut.fits");
  core::ImageD image(128, 128);
  io::write_image(path, image, io::Header());
  std::ofstream(path, std::ios::binary | std::ios::app) << "XTENSION= 'IMAGE   '" << std::string(1000, ' ');
  return path;
}

TEST(MeasureInputs, AFileCutAfterItsFirstHduIsTruncated) {
  TempDir dir;
  const std::string cut = write_truncated_two_hdu_file(dir);
  MeasureRequest req;
  req.image_path = cut;
  req.renoise = RenoiseMode::kNone;
  req.settings.observation.pixel_scale = 0.2;
  req.settings.observation.noise_variance = 0.01;
  std::string message;
  EXPECT_EQ(code_of([&] { (void)measure_image(req); }, &message), core::ErrorCode::kDataLoss) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  EXPECT_EQ(code_of([&] { check_fits_input(cut, "catalogue"); }), core::ErrorCode::kDataLoss);
}

TEST(MeasureInputs, FifosAreRefusedAndNonFitsFilesKeepTheReadersMessage) {
  TempDir dir;
  const std::string fifo = dir.file("fifo.fits");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string message;
  EXPECT_EQ(code_of([&] { check_fits_input(fifo, "image"); }, &message), core::ErrorCode::kInvalidArgument);
  EXPECT_NE(message.find("FIFO"), std::string::npos) << message;
  const std::string text = dir.file("text.fits");
  std::ofstream(text) << "not FITS";
  EXPECT_EQ(code_of([&] { check_fits_input(text, "image"); }), core::ErrorCode::kOk);
  MeasureRequest req;
  req.image_path = text;
  req.renoise = RenoiseMode::kNone;
  EXPECT_EQ(code_of([&] { (void)measure_image(req); }, &message), core::ErrorCode::kDataLoss);
  EXPECT_NE(message.find("not a FITS file"), std::string::npos) << message;
}

}  // namespace
}  // namespace anacal::pipeline
