#include "anacal/io/fits_cube.h"

#include <limits>

#include "anacal/core/error.h"
#include "fits_handle.h"

namespace anacal::io {
namespace {

using core::ErrorCode;
using detail::FitsFile;
using detail::HduInfo;

bool is_cube(const HduInfo& h) {
  return h.type == IMAGE_HDU && h.naxis == 3 && h.naxes[0] > 0 && h.naxes[1] > 0 && h.naxes[2] > 0;
}

}  // namespace

FitsCube read_image_cube(const std::string& path, const HduSelector& sel, std::int64_t max_pixels) {
  FitsFile file = FitsFile::open_read(path);
  std::vector<HduInfo> seen;
  std::optional<HduInfo> found = detail::find_selected_hdu(file, sel, &seen);
  if (sel.is_first_image()) {
    found = detail::find_hdu(file, is_cube, &seen);
    if (!found)
      core::fail(ErrorCode::kFailedPrecondition,
                 path + ": no 3-D image HDU (a cube of planes; found: " + detail::describe_all(seen) + ")");
  }
  if (!is_cube(*found))
    core::fail(ErrorCode::kFailedPrecondition,
               path + ": " + sel.describe() + " is not a 3-D image cube [" + found->describe() + "]");
  const HduInfo& info = *found;
  const std::string what = "HDU " + std::to_string(info.index);
  const std::int64_t nx = info.naxes[0], ny = info.naxes[1], nc = info.naxes[2];
  if (max_pixels >= 0 && (nx > max_pixels / ny || nx * ny > max_pixels / nc))
    core::fail(ErrorCode::kResourceExhausted, path + ": cube " + std::to_string(nx) + "x" + std::to_string(ny) + "x" +
                                                  std::to_string(nc) + " in " + what +
                                                  " has more pixels than the limit of " + std::to_string(max_pixels));
  fitsfile* f = file.get();
  int status = 0;
  const int compressed = fits_is_compressed_image(f, &status);
  status = 0;
  detail::check_data_present(f, path, file.file_size(), what);
  detail::check_scaling(f, path, what);
  detail::check_compressed_image(f, path, what, /*check_streams=*/true);

  FitsCube out;
  out.hdu_index = info.index;
  out.bitpix = info.bitpix;
  double nan = std::numeric_limits<double>::quiet_NaN();
  const bool integer = info.bitpix > 0;
  for (std::int64_t c = 0; c < nc; ++c) {
    core::ImageD plane(nx, ny);
    LONGLONG first[3] = {1, 1, static_cast<LONGLONG>(c + 1)};
    int anynul = 0;
    fits_read_pixll(f, TDOUBLE, first, static_cast<LONGLONG>(nx * ny), integer || compressed ? &nan : nullptr,
                    plane.data(), &anynul, &status);
    detail::check_fits(status, ErrorCode::kDataLoss, path,
                       "cannot read plane " + std::to_string(c) + " of " + what + " (truncated or corrupt)");
    out.planes.push_back(std::move(plane));
  }
  out.header = detail::read_current_header(f, path);
  file.close();
  return out;
}

}  // namespace anacal::io
