#include "anacal/pipeline/shear.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "anacal/core/error.h"

namespace anacal::pipeline {

ShearColumns ShearColumns::from_table(const io::Table& t, const std::string& name) {
  for (const char* c : {"x", "y", "fpfs_w", "fpfs_e1", "fpfs_e2", "fpfs_de1_dg1", "fpfs_de2_dg2", "fpfs_dw_dg1", "fpfs_dw_dg2"})
    if (!t.find(c)) core::fail(core::ErrorCode::kInvalidArgument, name + ": not an FPFS catalogue: no column '" + c + "'");
  ShearColumns s;
  s.x = t.as_double("x");
  s.y = t.as_double("y");
  s.w = t.as_double("fpfs_w");
  s.e1 = t.as_double("fpfs_e1");
  s.e2 = t.as_double("fpfs_e2");
  s.de1_dg1 = t.as_double("fpfs_de1_dg1");
  s.de2_dg2 = t.as_double("fpfs_de2_dg2");
  s.dw_dg1 = t.as_double("fpfs_dw_dg1");
  s.dw_dg2 = t.as_double("fpfs_dw_dg2");
  return s;
}

ShearSummary estimate_shear(const std::vector<ShearColumns>& catalogues, int groups_per_catalogue) {
  if (groups_per_catalogue < 1) core::fail(core::ErrorCode::kInvalidArgument, "jackknife groups must be >= 1");
  struct Sums {
    double we1 = 0, r1 = 0, we2 = 0, r2 = 0;
  };
  std::vector<Sums> groups;
  ShearSummary out;
  for (const ShearColumns& c : catalogues) {
    if (c.x.empty()) continue;
    const auto [xmin, xmax] = std::minmax_element(c.x.begin(), c.x.end());
    const auto [ymin, ymax] = std::minmax_element(c.y.begin(), c.y.end());
    const int side = std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(groups_per_catalogue)))));
    const double wx = (*xmax - *xmin) / side + 1e-9, wy = (*ymax - *ymin) / side + 1e-9;
    std::map<int, Sums> cells;
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      // A row with a non-finite value (catalogues written before rows were flagged) has no usable
      // weight; it would turn every sum into NaN.
      if (!(std::isfinite(c.w[i]) && std::isfinite(c.e1[i]) && std::isfinite(c.e2[i]) && std::isfinite(c.de1_dg1[i]) &&
            std::isfinite(c.de2_dg2[i]) && std::isfinite(c.dw_dg1[i]) && std::isfinite(c.dw_dg2[i]) &&
            std::isfinite(c.x[i]) && std::isfinite(c.y[i]))) {
        ++out.non_finite_rows;
        continue;
      }
      const int gx = std::min(side - 1, static_cast<int>((c.x[i] - *xmin) / wx));
      const int gy = std::min(side - 1, static_cast<int>((c.y[i] - *ymin) / wy));
      Sums& s = cells[gy * side + gx];
      s.we1 += c.w[i] * c.e1[i];
      s.r1 += c.dw_dg1[i] * c.e1[i] + c.w[i] * c.de1_dg1[i];
      s.we2 += c.w[i] * c.e2[i];
      s.r2 += c.dw_dg2[i] * c.e2[i] + c.w[i] * c.de2_dg2[i];
      out.sum_w += c.w[i];
      out.w_positive += c.w[i] > 0;
    }
    out.rows += c.x.size();
    for (const auto& [id, s] : cells) groups.push_back(s);
  }
  Sums total;
  for (const Sums& s : groups) {
    total.we1 += s.we1;
    total.r1 += s.r1;
    total.we2 += s.we2;
    total.r2 += s.r2;
  }
  out.groups = groups.size();
  const bool usable = out.w_positive > 0;  // else no estimate: NaN, reported as such by the callers
  out.g1 = {total.we1, total.r1, usable && total.r1 != 0 ? total.we1 / total.r1 : NAN, NAN};
  out.g2 = {total.we2, total.r2, usable && total.r2 != 0 ? total.we2 / total.r2 : NAN, NAN};
  const std::size_t n = groups.size();
  if (usable && n >= 2) {
    std::vector<double> j1(n), j2(n);
    for (std::size_t k = 0; k < n; ++k) {
      j1[k] = (total.we1 - groups[k].we1) / (total.r1 - groups[k].r1);
      j2[k] = (total.we2 - groups[k].we2) / (total.r2 - groups[k].r2);
    }
    auto jk_err = [n](const std::vector<double>& v) {
      double mean = 0;
      for (double x : v) mean += x;
      mean /= static_cast<double>(n);
      double s = 0;
      for (double x : v) s += (x - mean) * (x - mean);
      return std::sqrt(s * static_cast<double>(n - 1) / static_cast<double>(n));
    };
    out.g1.g_err = jk_err(j1);
    out.g2.g_err = jk_err(j2);
  }
  return out;
}

}  // namespace anacal::pipeline
