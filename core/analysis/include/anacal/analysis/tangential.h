#pragma once
// Per-source tangential quantities about a lens centre (docs/design/lensing.md §3, design README): with
// φ = atan2(y − Y, x − X) counter-clockwise from +x in the pixel frame (the frame of e1, e2),
//   e_T = −(ε1 cos 2φ + ε2 sin 2φ),  e_X = ε1 sin 2φ − ε2 cos 2φ  of the weighted ε = w e,
//   R_T = R11 cos² 2φ + R22 sin² 2φ,  R_X = R11 sin² 2φ + R22 cos² 2φ,
// with R_ii = dw/dg_i e_i + w de_i/dg_i (docs/design/fpfs.md §7.5; both terms, never dropped).
#include <optional>
#include <string>
#include <vector>

#include "anacal/io/table.h"

namespace anacal::analysis {

struct LensCenter {
  double x = 0, y = 0;  // pixels, 0-based, x = column
};

// One source relative to the centre.
struct TangentialSource {
  double theta = 0;  // separation, arcsec
  double e_t = 0, e_x = 0;  // of w e
  double r_t = 0, r_x = 0;
  double w = 0;
};

// The catalogue columns the profile needs, reduced to weighted ellipticities and responses.
struct SourceColumns {
  std::string name;  // file name or label, for messages
  double pixel_scale = 0;  // arcsec / pixel
  std::vector<double> x, y;  // pixels
  std::vector<double> we1, we2;  // w e_i
  std::vector<double> r11, r22;  // dw/dg_i e_i + w de_i/dg_i
  std::vector<double> w;
  std::optional<double> image_nx, image_ny;  // IMAGENX / IMAGENY of `anacal-cli measure`

  std::size_t size() const { return x.size(); }
  // Columns x, y, fpfs_e1, fpfs_de1_dg1, fpfs_e2, fpfs_de2_dg2, fpfs_w, fpfs_dw_dg1, fpfs_dw_dg2
  // (kInvalidArgument naming `name` and the missing column); non-finite values are an error
  // naming the row. The pixel scale is `pixel_scale` if given, else the header's PIXSCALE
  // (kInvalidArgument if neither, or not finite and > 0).
  static SourceColumns from_table(const io::Table& table, const std::string& name,
                                  std::optional<double> pixel_scale = std::nullopt);
};

// For one source at (dx, dy) arcsec from the centre (at the centre itself φ = 0).
TangentialSource tangential(double dx_arcsec, double dy_arcsec, double we1, double we2, double r11, double r22,
                            double w);

// Requires the centre inside the image (−0.5 <= X < IMAGENX − 0.5, same for Y) when the header
// gives its size, else inside the bounding box of the sources, unless allow_outside is set:
// kInvalidArgument naming the catalogue otherwise.
void check_center(const SourceColumns& sources, LensCenter center, bool allow_outside = false);

std::vector<TangentialSource> tangential_sources(const SourceColumns& sources, LensCenter center);

}  // namespace anacal::analysis
