#pragma once
// Catalogue rows from the linear modes (docs/design/fpfs.md §7-8, fpfs-anacal-notes.md §8): ellipticities e and
// q, the detection and selection weights, and their analytic shear responses. With renoising, the
// values come from x = g + y (image plus noise-image modes) and the linear-mode responses from
// x - 2y; without it both come from x = g.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "anacal/fpfs/types.h"
#include "anacal/io/table.h"

namespace anacal::fpfs {

// Effective cut parameters, all in mode units (flux/arcsec^2) except the dimensionless ones.
struct SelectionCuts {
  double c0 = 0;         // C in e = M22 / (M00 + C)
  double m00_min = 0;    // snr_min sigma0: centre of the lower M00 smoothstep
  double omega_m00 = 0;  // 1.6 sigma0: half width of both M00 smoothsteps
  std::optional<double> m00_max;  // centre of the upper M00 smoothstep (AnaCal: 500); nullopt = no cut
  double r2_min = 0;     // size cut on r2 = M20 + (1 - r2_min) M00
  double omega_r2 = 0;   // ... w2 = zeta(r2; omega_r2, omega_r2)
  double v_min = 0;      // neighbour smoothstep zeta(v_i; v_min, omega_v)
  double omega_v = 0;
  double pthres = 0;     // detection weight zeta(p; pthres, omega_det)
  double omega_det = 0.04;
};

// The shape columns of one kernel (AnaCal's FpfsShape): used for the extra kernels.
struct FpfsShape {
  double e1, de1_dg1, e2, de2_dg2;
  double q1, dq1_dg1, q2, dq2_dg2;
  double m00, dm00_dg1, dm00_dg2;
  double m20, dm20_dg1, dm20_dg2;
  double m22c, dm22c_dg1, m22s, dm22s_dg2;
};

// One catalogue row: AnaCal's columns (y, x, fpfs_e1, fpfs_de1_dg1, ...) without the prefix, in
// AnaCal's order, then anacald's additions.
struct FpfsRow {
  double y, x;  // detection pixel (or the forced position as given), 0-based, x = column
  double e1, de1_dg1, e2, de2_dg2;
  double q1, dq1_dg1, q2, dq2_dg2;
  double w, dw_dg1, dw_dg2;
  double m00, dm00_dg1, dm00_dg2;
  double m20, dm20_dg1, dm20_dg2;
  // anacald additions
  double flux;  // 2 pi sigma_h^2 M00, image flux units; exact only for point sources
  double snr;   // M00 / sigma0
  // kFlagNonFinite: some moment was not finite (pixels near the double range overflow the stamp's
  // FFT); the row is kept for the record but zero-weighted (w and its derivatives 0) and its
  // non-finite values are written as 0, so sums over rows (Σ w e, Σ R) need no special case.
  std::int32_t flag = 0;
};
inline constexpr std::int32_t kFlagNonFinite = 1;

// Flags (kFlagNonFinite) and zero-weights `row` if any of its values, or of `extra` (its extra
// kernels' shapes, may be empty), is not finite; returns whether it did. Finite rows are untouched.
bool flag_non_finite(FpfsRow& row, const std::vector<FpfsShape*>& extra = {});

// `x`: modes of the image (+ noise image when renoising); `y`: the noise-image modes or null.
FpfsRow make_row(const Position& position, const Modes& x, const Modes* y, const SelectionCuts& cuts,
                 double sigma_arcsec, double sigma0);
// Uses the 12 shapelet modes only.
FpfsShape make_shape(const Modes& x, const Modes* y, double c0);

// Shape columns of an extra kernel (sigma_shapelets1/2), aligned with the rows.
struct ExtraShapes {
  std::string prefix;   // "fpfs1_" or "fpfs2_"
  double sigma_arcsec = 0;
  std::vector<FpfsShape> shapes;
};

// The catalogue as a table: y, x (float64, TUNIT pix), AnaCal's fpfs_* columns verbatim and in
// order, then fpfs_flux, fpfs_snr and fpfs_flag (int32, 0 = measured), then each extra kernel's 18 <prefix>* columns (AnaCal's
// FpfsShape fields: e1, de1_dg1, e2, de2_dg2, q1, dq1_dg1, q2, dq2_dg2, m00, dm00_dg1, dm00_dg2,
// m20, dm20_dg1, dm20_dg2, m22c, dm22c_dg1, m22s, dm22s_dg2). m00/m20/m22 and their derivatives
// carry TUNIT arcsec-2 (flux/arcsec^2 with dimensionless image flux).
io::Table make_table(const std::vector<FpfsRow>& rows, const std::vector<ExtraShapes>& extra = {});

// Sigma w e_i / Sigma (dw/dg_i e_i + w de_i/dg_i), summed over all rows (w = 0 rows add nothing).
// Without a usable row (w > 0) the estimate does not exist: usable() is false and g1 = g2 = NaN.
struct ShearEstimate {
  std::size_t rows = 0, w_positive = 0;
  bool usable() const { return w_positive > 0 && sum_r11 != 0 && sum_r22 != 0; }
  double sum_w = 0;
  double sum_we1 = 0, sum_r11 = 0, g1 = 0;
  double sum_we2 = 0, sum_r22 = 0, g2 = 0;
};
ShearEstimate estimate_shear(const std::vector<FpfsRow>& rows);

}  // namespace anacal::fpfs
