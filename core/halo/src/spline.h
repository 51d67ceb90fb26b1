#pragma once
// The not-a-knot cubic spline colossus' tables use (FITPACK's interpolating k = 3 spline, scipy
// InterpolatedUnivariateSpline): the growth table, the P(k) table and the σ(R) nodes.
#include <vector>

namespace anacal::halo::detail {

// Second derivatives of the not-a-knot cubic spline through (x, y). Dense elimination: n is small.
std::vector<double> not_a_knot_second_derivatives(const std::vector<double>& x, const std::vector<double>& y);

// Value and slope of that spline at v (x ascending; extrapolates from the end intervals).
void spline_eval(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& m, double v,
                 double& value, double& slope);

}  // namespace anacal::halo::detail
