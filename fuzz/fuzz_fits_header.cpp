// io::read_header (every HDU selector kind) and io::pixel_scale_arcsec (PIXSCALE / CD / CDELT) on
// arbitrary bytes.
#include <cstddef>
#include <cstdint>

#include "anacal/io/fits_image.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace anacal;
  fuzz::MemFile file(data, size);
  for (const auto& sel : {io::HduSelector::first_image(), io::HduSelector::index(0), io::HduSelector::index(1),
                          io::HduSelector::name("SCI")}) {
    fuzz::expect_only_core_errors([&] {
      const io::Header h = io::read_header(file.path(), sel);
      fuzz::expect_only_core_errors([&] { (void)io::pixel_scale_arcsec(h); });
    });
  }
  return 0;
}
