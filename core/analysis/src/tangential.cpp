#include "anacal/analysis/tangential.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"

namespace anacal::analysis {
namespace {

using core::ErrorCode;

}  // namespace

SourceColumns SourceColumns::from_table(const io::Table& table, const std::string& name,
                                        std::optional<double> pixel_scale) {
  static const char* const kColumns[] = {"x", "y", "fpfs_e1", "fpfs_de1_dg1", "fpfs_e2",
                                         "fpfs_de2_dg2", "fpfs_w", "fpfs_dw_dg1", "fpfs_dw_dg2"};
  for (const char* c : kColumns)
    if (!table.find(c))
      core::fail(ErrorCode::kInvalidArgument, name + ": no column '" + c + "' (an FPFS catalogue from anacal-cli measure has it)");
  SourceColumns s;
  s.name = name;
  if (pixel_scale) {
    s.pixel_scale = *pixel_scale;
  } else if (const auto p = table.header().get_double("PIXSCALE")) {
    s.pixel_scale = *p;
  } else {
    core::fail(ErrorCode::kInvalidArgument, name + ": no PIXSCALE in the header; give the pixel scale (--pixel-scale)");
  }
  if (!std::isfinite(s.pixel_scale) || !(s.pixel_scale > 0))
    core::fail(ErrorCode::kInvalidArgument, name + ": pixel scale " + core::format_significant(s.pixel_scale, 10) + " must be finite and > 0");
  s.x = table.as_double("x");
  s.y = table.as_double("y");
  const auto e1 = table.as_double("fpfs_e1"), de1 = table.as_double("fpfs_de1_dg1");
  const auto e2 = table.as_double("fpfs_e2"), de2 = table.as_double("fpfs_de2_dg2");
  s.w = table.as_double("fpfs_w");
  const auto dw1 = table.as_double("fpfs_dw_dg1"), dw2 = table.as_double("fpfs_dw_dg2");
  const std::size_t n = s.x.size();
  s.we1.resize(n);
  s.we2.resize(n);
  s.r11.resize(n);
  s.r22.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.we1[i] = s.w[i] * e1[i];
    s.we2[i] = s.w[i] * e2[i];
    s.r11[i] = dw1[i] * e1[i] + s.w[i] * de1[i];
    s.r22[i] = dw2[i] * e2[i] + s.w[i] * de2[i];
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !std::isfinite(s.we1[i]) || !std::isfinite(s.we2[i]) ||
        !std::isfinite(s.r11[i]) || !std::isfinite(s.r22[i]) || !std::isfinite(s.w[i]))
      core::fail(ErrorCode::kInvalidArgument, name + ": row " + std::to_string(i) + " has a non-finite position, shape, weight or response");
  }
  if (const auto nx = table.header().get_double("IMAGENX")) s.image_nx = *nx;
  if (const auto ny = table.header().get_double("IMAGENY")) s.image_ny = *ny;
  return s;
}

TangentialSource tangential(double dx, double dy, double we1, double we2, double r11, double r22, double w) {
  TangentialSource t;
  const double r2 = dx * dx + dy * dy;
  t.theta = std::sqrt(r2);
  // cos 2φ and sin 2φ without trigonometry.
  const double c = r2 > 0 ? (dx * dx - dy * dy) / r2 : 1.0;
  const double s = r2 > 0 ? 2.0 * dx * dy / r2 : 0.0;
  t.e_t = -(we1 * c + we2 * s);
  t.e_x = we1 * s - we2 * c;
  t.r_t = r11 * c * c + r22 * s * s;
  t.r_x = r11 * s * s + r22 * c * c;
  t.w = w;
  return t;
}

void check_center(const SourceColumns& src, LensCenter center, bool allow_outside) {
  if (!std::isfinite(center.x) || !std::isfinite(center.y))
    core::fail(ErrorCode::kInvalidArgument, src.name + ": the lens centre must be finite");
  if (allow_outside) return;
  double x0, x1, y0, y1;
  std::string what;
  if (src.image_nx && src.image_ny) {
    x0 = -0.5, y0 = -0.5, x1 = *src.image_nx - 0.5, y1 = *src.image_ny - 0.5;
    what = "the image (IMAGENX x IMAGENY = " + core::format_significant(*src.image_nx, 10) + " x " + core::format_significant(*src.image_ny, 10) + ")";
  } else {
    if (src.size() == 0) return;
    x0 = *std::min_element(src.x.begin(), src.x.end());
    x1 = *std::max_element(src.x.begin(), src.x.end());
    y0 = *std::min_element(src.y.begin(), src.y.end());
    y1 = *std::max_element(src.y.begin(), src.y.end());
    what = "the extent of the sources [" + core::format_significant(x0, 10) + ", " + core::format_significant(x1, 10) + "] x [" + core::format_significant(y0, 10) + ", " + core::format_significant(y1, 10) + "]";
  }
  if (center.x < x0 || center.x > x1 || center.y < y0 || center.y > y1)
    core::fail(ErrorCode::kInvalidArgument, src.name + ": the lens centre (" + core::format_significant(center.x, 10) + ", " + core::format_significant(center.y, 10) +
                                                ") lies outside " + what + "; allow it explicitly if intended");
}

std::vector<TangentialSource> tangential_sources(const SourceColumns& src, LensCenter center) {
  std::vector<TangentialSource> out(src.size());
  for (std::size_t i = 0; i < src.size(); ++i)
    out[i] = tangential((src.x[i] - center.x) * src.pixel_scale, (src.y[i] - center.y) * src.pixel_scale, src.we1[i],
                        src.we2[i], src.r11[i], src.r22[i], src.w[i]);
  return out;
}

}  // namespace anacal::analysis
