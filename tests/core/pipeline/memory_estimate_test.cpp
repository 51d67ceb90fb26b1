// The measurement's memory estimate: its parts follow the image size and the renoising mode, and
// the image size comes from the header alone.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "anacal/core/error.h"
#include "anacal/io/fits_image.h"
#include "anacal/pipeline/measure.h"

namespace anacal::pipeline {
namespace {

TEST(MemoryEstimate, ImagesDominateAndRenoisingDoublesThem) {
  const MemoryEstimate none = estimate_measure_memory(4096, 2048, RenoiseMode::kNone, 2);
  const MemoryEstimate seed = estimate_measure_memory(4096, 2048, RenoiseMode::kSeed, 2);
  EXPECT_EQ(none.image, 8LL * 4096 * 2048);
  EXPECT_EQ(none.noise, 0);
  EXPECT_EQ(seed.noise, seed.image);
  EXPECT_EQ(estimate_measure_memory(4096, 2048, RenoiseMode::kNoiseImage, 2).noise, seed.image);
  EXPECT_GT(estimate_measure_memory(4096, 2048, RenoiseMode::kSeed, 8).workspaces, seed.workspaces);
  EXPECT_GT(seed.catalogue, 0);
  EXPECT_LT(seed.catalogue + seed.workspaces, seed.image / 2);
  EXPECT_EQ(seed.mask, 4096LL * 2048);  // the effective mask, one byte a pixel (NaN pixels are always masked)
  EXPECT_EQ(seed.total(), seed.image + seed.noise + seed.workspaces + seed.catalogue + seed.mask);
  EXPECT_NE(describe(seed).find("image 67.1"), std::string::npos) << describe(seed);
}

TEST(MemoryEstimate, ReadsOnlyTheHeaderAndHonoursMaxPixels) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("anacal_memory_estimate_test_" + std::to_string(::getpid()) + ".fits");
  io::ImageWriteOptions wo;
  wo.overwrite = true;
  io::write_image(path.string(), core::ImageD(120, 80), io::Header{}, wo);
  MeasureRequest req;
  req.image_path = path.string();
  req.renoise = RenoiseMode::kNone;
  req.threads = 1;
  const MemoryEstimate m = estimate_measure_memory(req);
  EXPECT_EQ(m.nx, 120);
  EXPECT_EQ(m.ny, 80);
  EXPECT_EQ(m.image, 8 * 120 * 80);
  req.max_pixels = 120 * 80 - 1;
  try {
    estimate_measure_memory(req);
    ADD_FAILURE() << "expected kResourceExhausted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kResourceExhausted);
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace anacal::pipeline
