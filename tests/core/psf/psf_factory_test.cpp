#include "anacal/psf/psf_factory.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include "anacal/core/error.h"
#include "anacal/io/fits_image.h"
#include "anacal/psf/gaussian.h"
#include "anacal/psf/moffat.h"
#include "psf_test_util.h"
#include "error_code.h"

namespace anacal::psf {
namespace {

using anacal::testing::code_of;  // tests/support/error_code.h

TEST(MakeProfile, BuildsTheAnalyticModels) {
  config::PsfSettings s;  // moffat, fwhm 0.8, beta 2.5
  const auto moffat = make_profile(s);
  const auto* m = dynamic_cast<const Moffat*>(moffat.get());
  ASSERT_NE(m, nullptr);
  EXPECT_NEAR(m->fwhm(), 0.8, 1e-15);
  EXPECT_EQ(m->beta(), 2.5);

  s.model = "gaussian";
  s.fwhm = 0.7;
  const auto gauss = make_profile(s);
  const auto* g = dynamic_cast<const Gaussian*>(gauss.get());
  ASSERT_NE(g, nullptr);
  EXPECT_NEAR(g->fwhm(), 0.7, 1e-15);
}

TEST(MakeProfile, RejectsImageUnknownAndBadValuesNamingTheKey) {
  config::PsfSettings s;
  s.model = "image";
  EXPECT_EQ(code_of([&] { make_profile(s); }), core::ErrorCode::kInvalidArgument);
  s.model = "airy";
  try {
    make_profile(s);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("observation.psf.model"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("airy"), std::string::npos);
  }
  s.model = "moffat";
  s.beta = 1.0;
  try {
    make_profile(s);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("observation.psf.beta"), std::string::npos);
  }
  s.beta = 2.5;
  s.fwhm = -0.8;
  EXPECT_EQ(code_of([&] { make_profile(s); }), core::ErrorCode::kInvalidArgument);
}

TEST(MakePsfImage, MoffatIsTheFpfsReferencePsf) {
  const config::PsfSettings s;
  const PsfProduct p = make_psf_image(s, 64, 0.2);
  const core::ImageD ref = testing::read_reference("fpfs/isolated_exp/psf.fits");
  EXPECT_LE(testing::max_rel_peak_diff(p.psf.image, ref), 1e-6);
  EXPECT_NEAR(testing::sum(p.psf.image), 1.0, 1e-14);
  EXPECT_NEAR(p.psf.input_sum, 0.99902, 1e-5);
  EXPECT_EQ(p.description, "moffat fwhm=0.8 beta=2.5 auto 64x64 @0.2");
  EXPECT_EQ(p.sha256.size(), 64u);
  EXPECT_EQ(make_psf_image(s, 64, 0.2).sha256, p.sha256);  // deterministic
  EXPECT_NE(make_psf_image(s, 64, 0.25).sha256, p.sha256);
}

TEST(MakePsfImage, GaussianIsNormalisedAndCentred) {
  config::PsfSettings s;
  s.model = "gaussian";
  s.fwhm = 0.8;
  const PsfProduct p = make_psf_image(s, 48, 0.2);
  EXPECT_EQ(p.psf.image.nx(), 48);
  EXPECT_NEAR(testing::sum(p.psf.image), 1.0, 1e-14);
  EXPECT_NEAR(p.psf.centroid_x, 24.0, 1e-4);
  EXPECT_NEAR(p.psf.centroid_y, 24.0, 1e-4);
  EXPECT_EQ(p.description, "gaussian fwhm=0.8 auto 48x48 @0.2");
  EXPECT_EQ(code_of([&] { make_psf_image(s, 64, 0.0); }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([&] { make_psf_image(s, 4, 0.2); }), core::ErrorCode::kInvalidArgument);
}

TEST(MakePsfImage, ReadsAndPreparesAnImage) {
  config::PsfSettings s;
  s.model = "image";
  s.file = testing::reference_path("fpfs/isolated_exp/psf.fits");
  const core::ImageD ref = testing::read_reference("fpfs/isolated_exp/psf.fits");
  for (const char* hdu : {"", "0"}) {
    s.hdu = hdu;
    const PsfProduct p = make_psf_image(s, 64, 0.2);
    EXPECT_LE(testing::max_rel_peak_diff(p.psf.image, ref), 1e-14);
    EXPECT_EQ(p.description, "image " + s.file + "[0] 64x64 -> 64x64");
  }
  // The rendered model and the file it was written to agree to 1e-6 of the peak, not bit for bit.
  EXPECT_NE(make_psf_image(s, 64, 0.2).sha256, make_psf_image(config::PsfSettings{}, 64, 0.2).sha256);

  // A 49 x 49 xlens-style image written by io is padded back onto the 64 grid.
  const std::string dir = std::filesystem::temp_directory_path() / ("anacal_psf_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  core::ImageD small(49, 49);
  for (int j = 0; j < 49; ++j)
    for (int i = 0; i < 49; ++i) small(j, i) = ref(j + 8, i + 8);
  const std::string path = dir + "/psf49.fits";
  io::write_image(path, small, io::Header{}, {});
  s.file = path;
  s.hdu = "";
  const PsfProduct padded = make_psf_image(s, 64, 0.2);
  EXPECT_EQ(padded.psf.input_centre_x, 24);
  const double kept = testing::sum(small);
  EXPECT_NEAR(padded.psf.image(32, 32), ref(32, 32) / kept, 1e-15);
  EXPECT_EQ(padded.psf.image(0, 0), 0.0);
  std::filesystem::remove_all(dir);

  s.file = "/nonexistent/psf.fits";
  EXPECT_EQ(code_of([&] { make_psf_image(s, 64, 0.2); }), core::ErrorCode::kNotFound);
  s.file.clear();
  EXPECT_EQ(code_of([&] { make_psf_image(s, 64, 0.2); }), core::ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace anacal::psf
