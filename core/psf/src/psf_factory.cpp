#include "anacal/psf/psf_factory.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "anacal/io/fits_image.h"
#include "anacal/psf/draw.h"
#include "anacal/psf/gaussian.h"
#include "anacal/psf/moffat.h"

namespace anacal::psf {
namespace {

using core::ErrorCode;

void require_positive(double value, const char* key) {
  if (!std::isfinite(value) || value <= 0) {
    std::ostringstream msg;
    msg << key << " must be finite and > 0, got " << value;
    core::fail(ErrorCode::kInvalidArgument, msg.str());
  }
}

std::string pixels_sha256(const core::ImageD& image) {
  core::Sha256 hash;
  for (double v : image.values()) {
    std::uint64_t bits = std::bit_cast<std::uint64_t>(v);
    unsigned char bytes[8];
    for (int b = 0; b < 8; ++b) bytes[b] = static_cast<unsigned char>(bits >> (8 * b));  // little-endian
    hash.update(bytes, sizeof bytes);
  }
  return hash.hex_digest();
}

}  // namespace

std::unique_ptr<Profile> make_profile(const config::PsfSettings& settings) {
  if (settings.model == "moffat") {
    require_positive(settings.fwhm, "observation.psf.fwhm");
    if (!std::isfinite(settings.beta) || settings.beta <= 1.1) {
      std::ostringstream msg;
      msg << "observation.psf.beta must be > 1.1 for an untruncated Moffat, got " << settings.beta;
      core::fail(ErrorCode::kInvalidArgument, msg.str());
    }
    return std::make_unique<Moffat>(Moffat::from_fwhm(settings.beta, settings.fwhm));
  }
  if (settings.model == "gaussian") {
    require_positive(settings.fwhm, "observation.psf.fwhm");
    return std::make_unique<Gaussian>(Gaussian::from_fwhm(settings.fwhm));
  }
  if (settings.model == "image") {
    core::fail(ErrorCode::kInvalidArgument, "observation.psf.model = image has no analytic profile (use make_psf_image)");
  }
  core::fail(ErrorCode::kInvalidArgument,
             "observation.psf.model: unknown model '" + settings.model + "' (expected moffat, gaussian or image)");
}

PsfProduct make_psf_image(const config::PsfSettings& settings, int npix, double pixel_scale) {
  if (npix < 8) core::fail(ErrorCode::kInvalidArgument, "PSF image size npix must be at least 8, got " + std::to_string(npix));
  PsfProduct product;
  std::ostringstream description;
  if (settings.model == "image") {
    if (settings.file.empty()) {
      core::fail(ErrorCode::kInvalidArgument, "observation.psf.file must be set when observation.psf.model = image");
    }
    io::ImageReadOptions options;
    options.hdu = io::HduSelector::parse(settings.hdu);
    const io::FitsImage fits = io::read_image(settings.file, options);
    product.psf = prepare_psf_image(fits.pixels, npix);
    description << "image " << settings.file << "[" << fits.hdu_index << "] " << fits.pixels.nx() << "x"
                << fits.pixels.ny() << " -> " << npix << "x" << npix;
  } else {
    const auto profile = make_profile(settings);
    require_positive(pixel_scale, "pixel_scale");
    DrawOptions options;
    options.nx = options.ny = npix;
    options.pixel_scale = pixel_scale;
    options.method = DrawMethod::kAuto;
    options.centre = StampCentre::kIndex;
    product.psf = prepare_psf_image(draw(*profile, options), npix);  // normalises to sum 1
    description << settings.model << " fwhm=" << settings.fwhm;
    if (settings.model == "moffat") description << " beta=" << settings.beta;
    description << " auto " << npix << "x" << npix << " @" << pixel_scale;
  }
  product.description = description.str();
  product.sha256 = pixels_sha256(product.psf.image);
  return product;
}

}  // namespace anacal::psf
