// io::read_image and io::read_image_shape on arbitrary bytes (plain and tile-compressed images).
#include <cstddef>
#include <cstdint>

#include "anacal/io/fits_image.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace anacal;
  fuzz::MemFile file(data, size);
  io::ImageReadOptions options;
  options.max_pixels = 1 << 22;  // the daemon's limit is larger; this keeps runs fast
  fuzz::expect_only_core_errors([&] { io::read_image_shape(file.path()); });
  fuzz::expect_only_core_errors([&] { io::read_image(file.path(), options); });
  options.allow_nonfinite = true;
  options.hdu = io::HduSelector::index(1);
  fuzz::expect_only_core_errors([&] { io::read_image(file.path(), options); });
  return 0;
}
