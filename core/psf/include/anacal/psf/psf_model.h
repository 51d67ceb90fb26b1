#pragma once
// A PSF that may vary across the field (AnaCal's `psf_object`, docs/design/fpfs.md §3.1). The
// estimator asks a model once per detection, at the integer detection pixel (x = column, y = row),
// for the cell the pixel lies in, and draws the PSF once per distinct cell: cell() is a cache key,
// and two pixels with the same cell must get the same image from at(). A model whose PSF changes
// at every pixel (PSFEx polynomials, LSST's CoaddPsf) returns a key per pixel, e.g. y * nx + x,
// or quantises positions to the accuracy it wants cached.
//
// Images are npix x npix with the profile centre on index (npix/2, npix/2) and normally of unit
// sum, like the measurement PSF of fpfs::EstimatorOptions; they are used as returned (AnaCal does
// not renormalise a drawn PSF). Implementations must be thread-safe (const calls from workers).
#include <cstdint>
#include <memory>
#include <string>

#include "anacal/core/image.h"

namespace anacal::psf {

class PsfModel {
 public:
  virtual ~PsfModel() = default;
  virtual int npix() const = 0;
  // The cache key of pixel (x, y); >= 0. Pixels outside the image are allowed (clamped or
  // extrapolated as the model defines).
  virtual std::int64_t cell(std::int64_t x, std::int64_t y) const = 0;
  // The PSF image for a source at pixel (x, y).
  virtual core::ImageD at(std::int64_t x, std::int64_t y) const = 0;
  // One line for logs and headers: "constant", "grid 3x3 (psf_grid.json)".
  virtual std::string describe() const = 0;
};

// The same PSF everywhere (cell 0): measuring with it equals measuring without a model, bit for bit.
class ConstantPsf final : public PsfModel {
 public:
  explicit ConstantPsf(core::ImageD image);
  int npix() const override { return static_cast<int>(image_.nx()); }
  std::int64_t cell(std::int64_t, std::int64_t) const override { return 0; }
  core::ImageD at(std::int64_t, std::int64_t) const override { return image_; }
  std::string describe() const override { return "constant"; }

 private:
  core::ImageD image_;
};

}  // namespace anacal::psf
