#include "anacal/fpfs/catalogue.h"

#include <cmath>
#include <numbers>

#include "anacal/fpfs/smoothstep.h"

namespace anacal::fpfs {
namespace {

// Shear responses of the shapelet modes at gamma = 0 (docs/design/fpfs.md §7.1), from the response modes xx.
struct ShapeletResponse {
  double dm00_dg1, dm00_dg2, dm20_dg1, dm20_dg2, dm22c_dg1, dm22s_dg2, dm42c_dg1, dm42s_dg2;
};

ShapeletResponse shapelet_response(const Modes& xx) {
  ShapeletResponse r;
  r.dm00_dg1 = -std::sqrt(2.0) * xx[kM22c];
  r.dm00_dg2 = -std::sqrt(2.0) * xx[kM22s];
  r.dm20_dg1 = -std::sqrt(6.0) * xx[kM42c];
  r.dm20_dg2 = -std::sqrt(6.0) * xx[kM42s];
  r.dm22c_dg1 = (1.0 / std::sqrt(2.0)) * (xx[kM00] - xx[kM40]) - std::sqrt(3.0) * xx[kM44c];
  r.dm22s_dg2 = (1.0 / std::sqrt(2.0)) * (xx[kM00] - xx[kM40]) + std::sqrt(3.0) * xx[kM44c];
  r.dm42c_dg1 = (std::sqrt(6.0) / 2.0) * (xx[kM20] - xx[kM60]) - std::sqrt(5.0) * xx[kM64c];
  r.dm42s_dg2 = (std::sqrt(6.0) / 2.0) * (xx[kM20] - xx[kM60]) + std::sqrt(5.0) * xx[kM64c];
  return r;
}

// Responses are evaluated at x - 2y (= g - y) when renoising, computed from x as AnaCal does.
Modes response_modes(const Modes& x, const Modes* y, int count) {
  if (!y) return x;
  Modes xx = x;
  for (int z = 0; z < count; ++z) xx[z] = x[z] - (*y)[z] * 2.0;
  return xx;
}

struct Ratio {
  double value, d;
};
// v / (m00 + C) and its derivative by the quotient rule.
Ratio ratio(double v, double dv, double dm00, double den) { return {v / den, dv / den - (dm00 * v) / (den * den)}; }

struct Weight {
  double w, dw_dg1, dw_dg2;
};

Weight selection_weight(const Modes& x, const ShapeletResponse& r, const SelectionCuts& c) {
  const double m00 = x[kM00];
  const double w0l = smoothstep(m00, c.m00_min, c.omega_m00);
  const double dw0l = smoothstep_derivative(m00, c.m00_min, c.omega_m00);
  double w0u = 1.0, dw0u = 0.0;
  if (c.m00_max) {
    w0u = smoothstep(-m00, -*c.m00_max, c.omega_m00);
    dw0u = smoothstep_derivative(-m00, -*c.m00_max, c.omega_m00);
  }
  const double r2l = m00 * (1.0 - c.r2_min) + x[kM20];
  const double w2l = smoothstep(r2l, c.omega_r2, c.omega_r2);
  const double dw2l = smoothstep_derivative(r2l, c.omega_r2, c.omega_r2);

  const double w0l_1 = dw0l * r.dm00_dg1, w0l_2 = dw0l * r.dm00_dg2;
  const double w0u_1 = dw0u * -r.dm00_dg1, w0u_2 = dw0u * -r.dm00_dg2;
  const double w2l_1 = dw2l * (r.dm00_dg1 * (1.0 - c.r2_min) + r.dm20_dg1);
  const double w2l_2 = dw2l * (r.dm00_dg2 * (1.0 - c.r2_min) + r.dm20_dg2);
  return {w0l * w0u * w2l, w0l_1 * w0u * w2l + w0l * w0u_1 * w2l + w0l * w0u * w2l_1,
          w0l_2 * w0u * w2l + w0l * w0u_2 * w2l + w0l * w0u * w2l_2};
}

Weight detection_weight(const Modes& x, const Modes& xx, const SelectionCuts& c) {
  double d[4], g1[4], g2[4];
  for (int i = 0; i < 4; ++i) {
    d[i] = smoothstep(x[kV0 + i], c.v_min, c.omega_v);
    const double slope = smoothstep_derivative(x[kV0 + i], c.v_min, c.omega_v);
    g1[i] = slope * xx[kDV0Dg1 + i];
    g2[i] = slope * xx[kDV0Dg2 + i];
  }
  const double p = d[0] * d[1] * d[2] * d[3];
  const double p1 = (g1[0] * d[1] * d[2] * d[3] + d[0] * g1[1] * d[2] * d[3]) +
                    (d[0] * d[1] * g1[2] * d[3] + d[0] * d[1] * d[2] * g1[3]);
  const double p2 = (g2[0] * d[1] * d[2] * d[3] + d[0] * g2[1] * d[2] * d[3]) +
                    (d[0] * d[1] * g2[2] * d[3] + d[0] * d[1] * d[2] * g2[3]);
  const double slope = smoothstep_derivative(p, c.pthres, c.omega_det);
  return {smoothstep(p, c.pthres, c.omega_det), slope * p1, slope * p2};
}

}  // namespace

FpfsShape make_shape(const Modes& x, const Modes* y, double c0) {
  const Modes xx = response_modes(x, y, kNumShapeletModes);
  const ShapeletResponse r = shapelet_response(xx);
  const double den = x[kM00] + c0;
  const Ratio e1 = ratio(x[kM22c], r.dm22c_dg1, r.dm00_dg1, den);
  const Ratio e2 = ratio(x[kM22s], r.dm22s_dg2, r.dm00_dg2, den);
  const Ratio q1 = ratio(x[kM42c], r.dm42c_dg1, r.dm00_dg1, den);
  const Ratio q2 = ratio(x[kM42s], r.dm42s_dg2, r.dm00_dg2, den);
  return {e1.value, e1.d, e2.value, e2.d, q1.value, q1.d, q2.value, q2.d,
          x[kM00],  r.dm00_dg1, r.dm00_dg2, x[kM20], r.dm20_dg1, r.dm20_dg2,
          x[kM22c], r.dm22c_dg1, x[kM22s], r.dm22s_dg2};
}

FpfsRow make_row(const Position& position, const Modes& x, const Modes* y, const SelectionCuts& cuts,
                 double sigma_arcsec, double sigma0) {
  const Modes xx = response_modes(x, y, kNumModes);
  const FpfsShape s = make_shape(x, y, cuts.c0);
  const Weight sel = selection_weight(x, shapelet_response(xx), cuts);
  const Weight det = detection_weight(x, xx, cuts);
  FpfsRow row;
  row.y = position.y;
  row.x = position.x;
  row.e1 = s.e1;
  row.de1_dg1 = s.de1_dg1;
  row.e2 = s.e2;
  row.de2_dg2 = s.de2_dg2;
  row.q1 = s.q1;
  row.dq1_dg1 = s.dq1_dg1;
  row.q2 = s.q2;
  row.dq2_dg2 = s.dq2_dg2;
  row.w = det.w * sel.w;
  row.dw_dg1 = det.w * sel.dw_dg1 + det.dw_dg1 * sel.w;
  row.dw_dg2 = det.w * sel.dw_dg2 + det.dw_dg2 * sel.w;
  row.m00 = s.m00;
  row.dm00_dg1 = s.dm00_dg1;
  row.dm00_dg2 = s.dm00_dg2;
  row.m20 = s.m20;
  row.dm20_dg1 = s.dm20_dg1;
  row.dm20_dg2 = s.dm20_dg2;
  row.flux = 2.0 * std::numbers::pi * sigma_arcsec * sigma_arcsec * x[kM00];
  row.snr = x[kM00] / sigma0;
  return row;
}

namespace {

struct ColumnSpec {
  const char* name;
  double FpfsRow::*field;
  const char* unit;
  const char* description;
};

const ColumnSpec kRowColumns[] = {
    {"y", &FpfsRow::y, "pix", "row of the detection pixel (or forced position), 0-based"},
    {"x", &FpfsRow::x, "pix", "column of the detection pixel (or forced position), 0-based"},
    {"fpfs_e1", &FpfsRow::e1, "", "ellipticity M22c/(M00+C)"},
    {"fpfs_de1_dg1", &FpfsRow::de1_dg1, "", "shear response de1/dg1"},
    {"fpfs_e2", &FpfsRow::e2, "", "ellipticity M22s/(M00+C)"},
    {"fpfs_de2_dg2", &FpfsRow::de2_dg2, "", "shear response de2/dg2"},
    {"fpfs_q1", &FpfsRow::q1, "", "4th-order shape M42c/(M00+C)"},
    {"fpfs_dq1_dg1", &FpfsRow::dq1_dg1, "", "shear response dq1/dg1"},
    {"fpfs_q2", &FpfsRow::q2, "", "4th-order shape M42s/(M00+C)"},
    {"fpfs_dq2_dg2", &FpfsRow::dq2_dg2, "", "shear response dq2/dg2"},
    {"fpfs_w", &FpfsRow::w, "", "total weight: detection weight x selection weight"},
    {"fpfs_dw_dg1", &FpfsRow::dw_dg1, "", "shear response dw/dg1"},
    {"fpfs_dw_dg2", &FpfsRow::dw_dg2, "", "shear response dw/dg2"},
    {"fpfs_m00", &FpfsRow::m00, "arcsec-2", "shapelet mode M00 of the deconvolved image"},
    {"fpfs_dm00_dg1", &FpfsRow::dm00_dg1, "arcsec-2", "shear response dM00/dg1"},
    {"fpfs_dm00_dg2", &FpfsRow::dm00_dg2, "arcsec-2", "shear response dM00/dg2"},
    {"fpfs_m20", &FpfsRow::m20, "arcsec-2", "shapelet mode M20 of the deconvolved image"},
    {"fpfs_dm20_dg1", &FpfsRow::dm20_dg1, "arcsec-2", "shear response dM20/dg1"},
    {"fpfs_dm20_dg2", &FpfsRow::dm20_dg2, "arcsec-2", "shear response dM20/dg2"},
    {"fpfs_flux", &FpfsRow::flux, "adu", "2 pi sigma_h^2 M00 in the image flux units (ADU, as AnaCal); exact for point sources"},
    {"fpfs_snr", &FpfsRow::snr, "", "M00 / sigma0 (detection S/N of M00)"},
};

struct ShapeColumnSpec {
  const char* name;
  double FpfsShape::*field;
  const char* unit;
};

const ShapeColumnSpec kShapeColumns[] = {
    {"e1", &FpfsShape::e1, ""},           {"de1_dg1", &FpfsShape::de1_dg1, ""},
    {"e2", &FpfsShape::e2, ""},           {"de2_dg2", &FpfsShape::de2_dg2, ""},
    {"q1", &FpfsShape::q1, ""},           {"dq1_dg1", &FpfsShape::dq1_dg1, ""},
    {"q2", &FpfsShape::q2, ""},           {"dq2_dg2", &FpfsShape::dq2_dg2, ""},
    {"m00", &FpfsShape::m00, "arcsec-2"}, {"dm00_dg1", &FpfsShape::dm00_dg1, "arcsec-2"},
    {"dm00_dg2", &FpfsShape::dm00_dg2, "arcsec-2"}, {"m20", &FpfsShape::m20, "arcsec-2"},
    {"dm20_dg1", &FpfsShape::dm20_dg1, "arcsec-2"}, {"dm20_dg2", &FpfsShape::dm20_dg2, "arcsec-2"},
    {"m22c", &FpfsShape::m22c, "arcsec-2"}, {"dm22c_dg1", &FpfsShape::dm22c_dg1, "arcsec-2"},
    {"m22s", &FpfsShape::m22s, "arcsec-2"}, {"dm22s_dg2", &FpfsShape::dm22s_dg2, "arcsec-2"},
};

}  // namespace

bool flag_non_finite(FpfsRow& row, const std::vector<FpfsShape*>& extra) {
  bool finite = true;
  for (const ColumnSpec& c : kRowColumns) finite &= std::isfinite(row.*c.field);
  for (const FpfsShape* s : extra)
    for (const ShapeColumnSpec& c : kShapeColumns) finite &= std::isfinite(s->*c.field);
  if (finite) return false;
  for (const ColumnSpec& c : kRowColumns)
    if (!std::isfinite(row.*c.field)) row.*c.field = 0.0;
  for (FpfsShape* s : extra)
    for (const ShapeColumnSpec& c : kShapeColumns)
      if (!std::isfinite(s->*c.field)) s->*c.field = 0.0;
  row.w = row.dw_dg1 = row.dw_dg2 = 0.0;
  row.flag |= kFlagNonFinite;
  return true;
}

io::Table make_table(const std::vector<FpfsRow>& rows, const std::vector<ExtraShapes>& extra) {
  io::Table table;
  for (const ColumnSpec& c : kRowColumns) {
    std::vector<double> values(rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) values[k] = rows[k].*c.field;
    table.add(c.name, std::move(values), c.unit, c.description);
  }
  std::vector<std::int32_t> flags(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) flags[k] = rows[k].flag;
  table.add("fpfs_flag", std::move(flags), "",
            "0 = measured; 1 = non-finite moments (extreme pixels): zero weight, non-finite values written as 0");
  for (const ExtraShapes& e : extra) {
    for (const ShapeColumnSpec& c : kShapeColumns) {
      std::vector<double> values(e.shapes.size());  // a length other than rows.size() is an add() error
      for (std::size_t k = 0; k < e.shapes.size(); ++k) values[k] = e.shapes[k].*c.field;
      table.add(e.prefix + c.name, std::move(values), c.unit,
                std::string(c.name) + " with sigma_h = " + std::to_string(e.sigma_arcsec) + " arcsec (use with fpfs_w)");
    }
  }
  return table;
}

ShearEstimate estimate_shear(const std::vector<FpfsRow>& rows) {
  ShearEstimate s;
  s.rows = rows.size();
  for (const FpfsRow& r : rows) {
    if (r.w > 0) ++s.w_positive;
    s.sum_w += r.w;
    s.sum_we1 += r.w * r.e1;
    s.sum_r11 += r.dw_dg1 * r.e1 + r.w * r.de1_dg1;
    s.sum_we2 += r.w * r.e2;
    s.sum_r22 += r.dw_dg2 * r.e2 + r.w * r.de2_dg2;
  }
  s.g1 = s.usable() ? s.sum_we1 / s.sum_r11 : std::nan("");
  s.g2 = s.usable() ? s.sum_we2 / s.sum_r22 : std::nan("");
  return s;
}

}  // namespace anacal::fpfs
