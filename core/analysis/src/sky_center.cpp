#include "anacal/analysis/sky_center.h"

#include <cmath>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/io/table.h"

namespace anacal::analysis {

LensCenter lens_center_from_radec(const std::vector<std::string>& catalogues, wcs::SkyPosition centre) {
  using core::ErrorCode;
  if (catalogues.empty()) core::fail(ErrorCode::kInvalidArgument, "--center-radec needs catalogues (their WCS)");
  auto num = [](double v) { return core::format_significant(v, 10); };
  LensCenter first{};
  for (std::size_t k = 0; k < catalogues.size(); ++k) {
    const std::string& path = catalogues[k];
    const io::Header header = io::read_catalogue_header(path);  // FITS or ECSV
    const std::optional<wcs::Wcs> w = wcs::Wcs::from_header(header, path);
    if (!w)
      core::fail(ErrorCode::kInvalidArgument,
                 path + ": --center-radec needs the image's celestial WCS in the catalogue header, and it has none "
                        "(measured from an image without a WCS, or with --ignore-wcs); give --center X,Y in pixels");
    const wcs::PixelPosition p = w->sky_to_pixel(centre);
    if (k == 0) {
      first = {p.x, p.y};
    } else if (std::hypot(p.x - first.x, p.y - first.y) > kSkyCenterAgreementPixels) {
      core::fail(ErrorCode::kInvalidArgument,
                 path + ": (RA, Dec) = (" + num(centre.ra) + ", " + num(centre.dec) + ") is pixel (" + num(p.x) + ", " +
                     num(p.y) + ") here but (" + num(first.x) + ", " + num(first.y) + ") in " + catalogues[0] +
                     ": the catalogues do not share one pixel frame; profile them separately");
    }
  }
  return first;
}

}  // namespace anacal::analysis
