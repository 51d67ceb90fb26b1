// measure_image with masks (issue 15 items 2 and 5, anacal.mask semantics): an all-zero mask
// changes nothing; masked pixels are zero in the image and in the renoising noise, generated or
// given; NaN pixels are masked, not fatal; the variance plane's median is the noise variance; the
// refusals of item 5 name their problem; zero detections give an empty catalogue.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <type_traits>
#include <fstream>
#include <limits>
#include <variant>

#include "anacal/core/error.h"
#include "anacal/fpfs/noise_image.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/table.h"
#include "anacal/pipeline/measure.h"
#include "reference_images.h"
#include "temp_dir.h"

namespace anacal::pipeline {
namespace {

using anacal::testing::TempDir;

constexpr double kVariance = 0.3549;
constexpr std::int64_t kSide = 512;

// The lower-left 512 x 512 of the reference image (sources and noise at the reference's level).
struct Inputs {
  TempDir dir;
  std::string image = dir.file("image.fits");
  core::ImageD pixels;
  Inputs() {
    const core::ImageD full = anacal::testing::read_reference("fpfs/isolated_exp/image.fits");
    pixels = core::ImageD(kSide, kSide);
    for (std::int64_t y = 0; y < kSide; ++y)
      for (std::int64_t x = 0; x < kSide; ++x) pixels(y, x) = full(y, x);
    io::write_image(image, pixels, io::Header());
  }
  std::string write(const std::string& name, const core::ImageD& plane) const {
    io::write_image(dir.file(name), plane, io::Header());
    return dir.file(name);
  }
};

MeasureRequest request(const Inputs& in) {
  MeasureRequest req;
  req.image_path = in.image;
  req.settings.observation.pixel_scale = 0.2;
  req.settings.observation.noise_variance = kVariance;
  req.settings.observation.psf.model = "image";
  req.settings.observation.psf.file = anacal::testing::reference_path("fpfs/isolated_exp/psf.fits");
  req.renoise = RenoiseMode::kSeed;
  req.noise_seed = 7;
  req.threads = 2;
  return req;
}

// Two columns bit for bit (so NaN ra/dec of an image without a WCS compare equal).
bool same_bits(const io::ColumnData& a, const io::ColumnData& b) {
  if (a.index() != b.index()) return false;
  return std::visit(
      [&b](const auto& x) {
        using V = std::decay_t<decltype(x)>;
        const V& y = std::get<V>(b);
        if constexpr (std::is_same_v<V, std::vector<bool>>) {
          return x == y;
        } else {
          return x.size() == y.size() &&
                 (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(typename V::value_type)) == 0);
        }
      },
      a);
}

// Every column of two catalogues, bit for bit (NaN == NaN).
void expect_same_columns(const io::Table& a, const io::Table& b) {
  ASSERT_EQ(a.columns().size(), b.columns().size());
  ASSERT_EQ(a.num_rows(), b.num_rows());
  for (std::size_t c = 0; c < a.columns().size(); ++c) {
    EXPECT_EQ(a.columns()[c].name, b.columns()[c].name);
    EXPECT_TRUE(same_bits(a.columns()[c].data, b.columns()[c].data)) << a.columns()[c].name;
  }
}

std::string error_of(const MeasureRequest& req, core::ErrorCode* code = nullptr) {
  try {
    (void)measure_image(req);
  } catch (const core::Error& e) {
    if (code) *code = e.code();
    return e.what();
  }
  return "";
}

// A rectangle and a bad column: 2.6% of the 512^2 image.
core::ImageD some_mask() {
  core::ImageD m(kSide, kSide, 0);
  for (std::int64_t y = 100; y < 160; ++y)
    for (std::int64_t x = 200; x < 300; ++x) m(y, x) = 1;
  for (std::int64_t y = 0; y < kSide; ++y) m(y, 386) = 4;  // 3 px from the sources at x ~ 383
  return m;
}

TEST(Masking, AnAllZeroMaskLeavesTheCatalogueBitIdentical) {
  const Inputs in;
  MeasureRequest plain = request(in);
  const MeasureOutcome a = measure_image(plain);
  ASSERT_GT(a.process.detections, 10u);
  MeasureRequest zero = plain;
  zero.masking.mask_path = in.write("zero.fits", core::ImageD(kSide, kSide, 0));
  const MeasureOutcome b = measure_image(zero);
  expect_same_columns(a.catalogue, b.catalogue);
  EXPECT_EQ(b.masking.counts.masked, 0);
  EXPECT_EQ(b.catalogue.header().get_string("MASKBITS"), "nonzero");
  // The new columns: id = row index, flags 0 and mask_fraction 0 away from masks and edges.
  const auto id = std::get<std::vector<std::int64_t>>(a.catalogue.at("id").data);
  const auto flags = std::get<std::vector<std::int32_t>>(a.catalogue.at("flags").data);
  for (std::size_t k = 0; k < id.size(); ++k) {
    EXPECT_EQ(id[k], static_cast<std::int64_t>(k));
    EXPECT_EQ(flags[k], 0);
  }
  const auto& names = a.catalogue.columns();
  EXPECT_EQ(names[names.size() - 3].name, "id");
  EXPECT_EQ(names.back().name, "mask_fraction");
}

TEST(Masking, MaskedPixelsAreZeroInTheGeneratedNoiseAsInAGivenNoiseImage) {
  const Inputs in;
  MeasureRequest seeded = request(in);
  seeded.masking.mask_path = in.write("mask.fits", some_mask());
  const MeasureOutcome a = measure_image(seeded);
  EXPECT_EQ(a.masking.counts.pixel_mask, 60 * 100 + kSide);
  // The same noise, generated here and given as an image (unmasked: the pipeline zeroes it).
  MeasureRequest given = seeded;
  given.renoise = RenoiseMode::kNoiseImage;
  given.noise_image_path = in.write("noise.fits", fpfs::generate_noise_image(kSide, kSide, kVariance, 7, 1));
  const MeasureOutcome b = measure_image(given);
  expect_same_columns(a.catalogue, b.catalogue);
  // ... and masking changed the measurement (it would not if the noise were left unmasked too).
  const MeasureOutcome plain = measure_image(request(in));
  EXPECT_FALSE(plain.catalogue.at("fpfs_e1").data == a.catalogue.at("fpfs_e1").data);
  const auto flags = std::get<std::vector<std::int32_t>>(a.catalogue.at("flags").data);
  const auto fraction = std::get<std::vector<double>>(a.catalogue.at("mask_fraction").data);
  int masked_rows = 0;
  for (std::size_t k = 0; k < flags.size(); ++k) {
    EXPECT_EQ((flags[k] & kFlagMasked) != 0, fraction[k] > 0);
    EXPECT_GE(fraction[k], 0.0);
    EXPECT_LE(fraction[k], 1.0);
    masked_rows += fraction[k] > 0;
  }
  EXPECT_GT(masked_rows, 0);
  EXPECT_EQ(a.catalogue.header().get_int("NMASKPIX"), 60 * 100 + kSide);
}

TEST(Masking, MaskBitsSelectPlanesOfTheMask) {
  const Inputs in;
  MeasureRequest req = request(in);
  req.masking.mask_path = in.write("mask.fits", some_mask());
  req.masking.mask_bits = "4";  // the bad column only
  const MeasureOutcome out = measure_image(req);
  EXPECT_EQ(out.masking.counts.pixel_mask, kSide);
  EXPECT_EQ(out.catalogue.header().get_string("MASKBITS"), "0x4");
}

TEST(Masking, NonFinitePixelsAreMaskedCountedAndFlagged) {
  Inputs in;
  core::ImageD pixels = in.pixels;
  for (std::int64_t x = 0; x < kSide; ++x) pixels(300, x) = std::numeric_limits<double>::quiet_NaN();
  pixels(20, 20) = std::numeric_limits<double>::infinity();
  const std::string nan_image = in.write("nan.fits", pixels);
  MeasureRequest req = request(in);
  req.image_path = nan_image;
  const MeasureOutcome out = measure_image(req);
  EXPECT_EQ(out.masking.counts.non_finite, kSide + 1);
  EXPECT_EQ(out.catalogue.header().get_int("NNANPIX"), kSide + 1);
  bool warned = false;
  for (const auto& w : out.warnings) warned |= w.find("non-finite") != std::string::npos;
  EXPECT_TRUE(warned);
  const auto flags = std::get<std::vector<std::int32_t>>(out.catalogue.at("flags").data);
  const auto y = out.catalogue.as_double("y"), x = out.catalogue.as_double("x");
  // The stamp about pixel c spans [c - 32, c + 32).
  auto in_stamp = [](double c, double v) { return v >= std::round(c) - 32 && v < std::round(c) + 32; };
  for (std::size_t k = 0; k < flags.size(); ++k)
    EXPECT_EQ((flags[k] & kFlagNonFinite) != 0, in_stamp(y[k], 300) || (in_stamp(y[k], 20) && in_stamp(x[k], 20)))
        << x[k] << ", " << y[k];
  // Equal to zeroing those pixels in a mask by hand.
  core::ImageD by_hand(kSide, kSide, 0);
  for (std::int64_t x = 0; x < kSide; ++x) by_hand(300, x) = 1;
  by_hand(20, 20) = 1;
  MeasureRequest masked = request(in);
  masked.masking.mask_path = in.write("row.fits", by_hand);
  const MeasureOutcome m = measure_image(masked);
  EXPECT_TRUE(m.catalogue.at("fpfs_e1").data == out.catalogue.at("fpfs_e1").data);
}

TEST(Masking, TheVariancePlanesMedianOverUnmaskedPixelsIsTheNoiseVariance) {
  const Inputs in;
  core::ImageD variance(kSide, kSide, kVariance);
  core::ImageD mask = some_mask();
  for (std::int64_t x = 0; x < kSide; ++x) variance(0, x) = 5.0;  // unmasked, moves no median
  variance(120, 250) = 0;                                         // masked: allowed
  variance(130, 250) = std::numeric_limits<double>::quiet_NaN();  // masked: allowed
  MeasureRequest req = request(in);
  req.settings.observation.noise_variance.reset();
  req.masking.mask_path = in.write("mask.fits", mask);
  req.masking.variance_path = in.write("variance.fits", variance);
  const MeasureOutcome out = measure_image(req);
  EXPECT_EQ(out.observation.noise_variance, kVariance);
  EXPECT_EQ(out.observation.noise_variance_source, "variance plane median (unmasked pixels)");
  EXPECT_EQ(out.catalogue.header().get_double("VARMED"), kVariance);
  // A configured noise variance as well is ambiguous.
  MeasureRequest both = req;
  both.settings.observation.noise_variance = 0.5;
  EXPECT_NE(error_of(both).find("drop one"), std::string::npos);
  // Zero, negative or NaN where unmasked: refused, counted, the first pixel named.
  variance(10, 11) = 0;
  variance(12, 3) = -1;
  req.masking.variance_path = in.write("bad_variance.fits", variance);
  core::ErrorCode code{};
  const std::string message = error_of(req, &code);
  EXPECT_EQ(code, core::ErrorCode::kInvalidArgument);
  EXPECT_NE(message.find("2 unmasked pixels that are not finite and > 0"), std::string::npos) << message;
  EXPECT_NE(message.find("x = 11, y = 10"), std::string::npos) << message;
}

TEST(Masking, RefusalsNameTheirProblem) {
  const Inputs in;
  core::ErrorCode code{};
  MeasureRequest shape = request(in);
  shape.masking.mask_path = in.write("small.fits", core::ImageD(kSide, kSide - 1, 0));
  EXPECT_NE(error_of(shape, &code).find("the mask is 512x511 but the image is 512x512"), std::string::npos);
  EXPECT_EQ(code, core::ErrorCode::kInvalidArgument);

  MeasureRequest variance_shape = request(in);
  variance_shape.settings.observation.noise_variance.reset();
  variance_shape.masking.variance_path = in.write("small_var.fits", core::ImageD(kSide - 1, kSide, 1));
  EXPECT_NE(error_of(variance_shape, &code).find("variance plane is 511x512"), std::string::npos);
  EXPECT_EQ(code, core::ErrorCode::kInvalidArgument);

  MeasureRequest stars = request(in);
  io::Table t;
  t.add("ra", std::vector<double>{1});
  t.add("dec", std::vector<double>{2});
  io::write_fits_table(in.dir.file("stars.fits"), t);
  stars.masking.star_catalog_path = in.dir.file("stars.fits");
  EXPECT_NE(error_of(stars, &code).find("needs a table with columns x, y, r"), std::string::npos);
  EXPECT_EQ(code, core::ErrorCode::kInvalidArgument);

  MeasureRequest all = request(in);
  all.masking.mask_path = in.write("all.fits", core::ImageD(kSide, kSide, 1));
  EXPECT_NE(error_of(all, &code).find("every pixel of the 512x512 image is masked"), std::string::npos);
  EXPECT_EQ(code, core::ErrorCode::kInvalidArgument);

  MeasureRequest bits = request(in);
  bits.masking.mask_bits = "1";
  EXPECT_NE(error_of(bits, &code).find("--mask-bits"), std::string::npos);
}

TEST(Masking, ZeroDetectionsGiveAnEmptyCatalogueAndAWarning) {
  const Inputs in;
  MeasureRequest req = request(in);
  core::ImageD mask(kSide, kSide, 1);
  mask(5, 5) = 0;  // one unmasked pixel, near the edge: nothing to detect
  req.masking.mask_path = in.write("almost_all.fits", mask);
  const MeasureOutcome out = measure_image(req);
  EXPECT_EQ(out.process.detections, 0u);
  EXPECT_EQ(out.catalogue.num_rows(), 0u);
  EXPECT_FALSE(out.shear.usable());
  ASSERT_FALSE(out.warnings.empty());
  EXPECT_NE(out.warnings.back().find("no detections"), std::string::npos);
  EXPECT_NO_THROW(io::fits_table_bytes(out.catalogue));
}

TEST(Masking, NearStarFlagAndTheMemoryEstimateCountsTheMask) {
  const Inputs in;
  MeasureRequest req = request(in);
  std::ofstream(in.dir.file("stars.csv")) << "x,y,r\n256,256,20\n";
  req.masking.star_catalog_path = in.dir.file("stars.csv");
  const MeasureOutcome out = measure_image(req);
  EXPECT_EQ(out.masking.counts.star_disc, out.masking.counts.masked);
  EXPECT_EQ(out.catalogue.header().get_int("NSTARDSC"), 1);
  const auto flags = std::get<std::vector<std::int32_t>>(out.catalogue.at("flags").data);
  const auto x = out.catalogue.as_double("x"), y = out.catalogue.as_double("y");
  for (std::size_t k = 0; k < flags.size(); ++k) {
    const double d2 = (x[k] - 256) * (x[k] - 256) + (y[k] - 256) * (y[k] - 256);
    EXPECT_EQ((flags[k] & kFlagNearStar) != 0, d2 < 40.0 * 40.0);
  }
  const MemoryEstimate plain = estimate_measure_memory(kSide, kSide, RenoiseMode::kSeed, 1);
  const MemoryEstimate masked = estimate_measure_memory(kSide, kSide, RenoiseMode::kSeed, 1, 0, 64, true, true);
  EXPECT_EQ(plain.mask, kSide * kSide);
  EXPECT_EQ(masked.mask - plain.mask, 16 * kSide * kSide);
}

}  // namespace
}  // namespace anacal::pipeline
