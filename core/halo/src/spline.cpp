#include "spline.h"

#include <cmath>
#include <cstddef>
#include <utility>

namespace anacal::halo::detail {

std::vector<double> not_a_knot_second_derivatives(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  std::vector<std::vector<double>> a(n, std::vector<double>(n + 1, 0.0));
  std::vector<double> h(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) h[i] = x[i + 1] - x[i];
  // Third derivative continuous at x1 and x_{n-2}.
  a[0][0] = -1.0 / h[0];
  a[0][1] = 1.0 / h[0] + 1.0 / h[1];
  a[0][2] = -1.0 / h[1];
  for (std::size_t i = 1; i + 1 < n; ++i) {
    a[i][i - 1] = h[i - 1];
    a[i][i] = 2.0 * (h[i - 1] + h[i]);
    a[i][i + 1] = h[i];
    a[i][n] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
  }
  a[n - 1][n - 3] = -1.0 / h[n - 3];
  a[n - 1][n - 2] = 1.0 / h[n - 3] + 1.0 / h[n - 2];
  a[n - 1][n - 1] = -1.0 / h[n - 2];
  for (std::size_t c = 0; c < n; ++c) {  // Gaussian elimination with partial pivoting
    std::size_t p = c;
    for (std::size_t r = c + 1; r < n; ++r)
      if (std::abs(a[r][c]) > std::abs(a[p][c])) p = r;
    std::swap(a[c], a[p]);
    for (std::size_t r = c + 1; r < n; ++r) {
      const double f = a[r][c] / a[c][c];
      for (std::size_t k = c; k <= n; ++k) a[r][k] -= f * a[c][k];
    }
  }
  std::vector<double> m(n);
  for (std::size_t r = n; r-- > 0;) {
    double s = a[r][n];
    for (std::size_t k = r + 1; k < n; ++k) s -= a[r][k] * m[k];
    m[r] = s / a[r][r];
  }
  return m;
}

void spline_eval(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& m, double v,
                 double& value, double& slope) {
  std::size_t i = 0;
  while (i + 2 < x.size() && v > x[i + 1]) ++i;
  const double h = x[i + 1] - x[i], a = (x[i + 1] - v) / h, b = (v - x[i]) / h;
  value = a * y[i] + b * y[i + 1] + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * h * h / 6.0;
  slope = (y[i + 1] - y[i]) / h + ((1.0 - 3.0 * a * a) * m[i] + (3.0 * b * b - 1.0) * m[i + 1]) * h / 6.0;
}

}  // namespace anacal::halo::detail
