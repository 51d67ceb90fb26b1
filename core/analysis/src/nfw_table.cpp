#include "nfw_table.h"

#include <cmath>

#include "anacal/lensing/nfw_functions.h"

namespace anacal::analysis::detail {

void NfwSplineTable::exact(double x, double& f_tilde, double& a_tilde) {
  const double f = lensing::nfw_f(x), g = lensing::nfw_g(x);
  const double s = (1.0 + x) * (1.0 + x);
  f_tilde = f * s;
  a_tilde = (2.0 * g / (x * x) - f) * s;
}

namespace {

// Second derivatives of the natural cubic spline through y on a uniform grid (Thomas algorithm).
std::vector<double> natural_spline_m(const std::vector<double>& y, double h) {
  const std::size_t n = y.size();
  std::vector<double> m(n, 0.0), c(n, 0.0), d(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double rhs = 6.0 * (y[i + 1] - 2.0 * y[i] + y[i - 1]) / (h * h);
    const double denom = 4.0 - c[i - 1];
    c[i] = 1.0 / denom;
    d[i] = (rhs - d[i - 1]) / denom;
  }
  for (std::size_t i = n - 2; i >= 1; --i) m[i] = d[i] - c[i] * m[i + 1];
  return m;
}

}  // namespace

NfwSplineTable::NfwSplineTable() {
  intervals_ = static_cast<int>((kUMax - kUMin) * kPerUnit);
  const double h = 1.0 / kPerUnit;
  const std::size_t n = static_cast<std::size_t>(intervals_) + 1;
  std::vector<double> yf(n), ya(n);
  for (std::size_t i = 0; i < n; ++i) exact(std::exp(kUMin + static_cast<double>(i) * h), yf[i], ya[i]);
  const std::vector<double> mf = natural_spline_m(yf, h), ma = natural_spline_m(ya, h);
  coef_.resize(static_cast<std::size_t>(intervals_) * 8);
  const double h2 = h * h;
  auto fill = [&](double* c, const std::vector<double>& y, const std::vector<double>& m, std::size_t i) {
    c[0] = y[i];
    c[1] = y[i + 1] - y[i] - h2 / 6.0 * (2.0 * m[i] + m[i + 1]);
    c[2] = 0.5 * h2 * m[i];
    c[3] = h2 / 6.0 * (m[i + 1] - m[i]);
  };
  for (std::size_t i = 0; i + 1 < n; ++i) {
    fill(&coef_[i * 8], yf, mf, i);
    fill(&coef_[i * 8 + 4], ya, ma, i);
  }
}

const NfwSplineTable& NfwSplineTable::get() {
  static const NfwSplineTable table;
  return table;
}

}  // namespace anacal::analysis::detail
