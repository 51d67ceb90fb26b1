#pragma once
// The shear estimate of one or more FPFS catalogues, g_i = Σ w e_i / Σ (dw/dg_i e_i + w de_i/dg_i),
// with a delete-one-group jackknife error over spatial groups of rows (neighbouring detections,
// e.g. the double detections of one galaxy, stay in the same group).
#include <string>
#include <vector>

#include "anacal/io/table.h"

namespace anacal::pipeline {

struct ShearComponent {
  double sum_we = 0, sum_r = 0;
  double g = 0, g_err = 0;  // estimate and jackknife standard error
};

struct ShearSummary {
  std::size_t rows = 0, w_positive = 0, groups = 0;
  std::size_t non_finite_rows = 0;  // skipped: a non-finite value in a column the estimate uses
  double sum_w = 0;
  ShearComponent g1, g2;
};

// Columns of one catalogue needed for the estimate (kInvalidArgument naming a missing column).
struct ShearColumns {
  std::vector<double> x, y, w, e1, e2, de1_dg1, de2_dg2, dw_dg1, dw_dg2;
  static ShearColumns from_table(const io::Table& table, const std::string& name);
};

// Without a row of w > 0 there is no estimate: g and g_err are NaN.
// Groups: the rows of each catalogue are binned on a grid of about `groups_per_catalogue` cells
// over their (x, y) extent; each non-empty cell of each catalogue is one jackknife group.
ShearSummary estimate_shear(const std::vector<ShearColumns>& catalogues, int groups_per_catalogue = 64);

}  // namespace anacal::pipeline
