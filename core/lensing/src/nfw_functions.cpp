#include "anacal/lensing/nfw_functions.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace anacal::lensing {
namespace {

// Inside |t| < 0.15 (0.74 < x < 1.35) the series is used; outside it the closed forms lose at
// most a factor ~1/(2|t|) < 4 to cancellation.
constexpr double kSeriesLimit = 0.15;
constexpr int kSeriesTerms = 40;  // 0.15^40 ~ 1e-33

// S(t) = Σ_{j>=0} t^j / (2j + 3) = (R(t) − 1)/t with R(t) = Σ_{k>=0} t^k / (2k + 1).
double series_s(double t) {
  double s = 0.0;
  for (int j = kSeriesTerms; j >= 0; --j) s = s * t + 1.0 / (2.0 * j + 3.0);
  return s;
}

double log_two_over_x(double x) { return std::numbers::ln2 - std::log(x); }  // finite for tiny x

}  // namespace

double nfw_f(double x) {
  const double t = (1.0 - x) / (1.0 + x);
  if (std::abs(t) < kSeriesLimit) {
    // F = [1 + 2 S(t)/(1 + x)] / (1 + x)^2: the closed forms divided through by x^2 − 1.
    const double xp1 = 1.0 + x;
    return (1.0 + 2.0 * series_s(t) / xp1) / (xp1 * xp1);
  }
  if (x < 1.0) {
    const double w2 = (1.0 - x) * (1.0 + x);
    const double w = std::sqrt(w2);
    const double arcosh_inv_x = std::log1p(w) - std::log(x);  // ln((1 + w)/x)
    return (arcosh_inv_x / w - 1.0) / w2;
  }
  const double w2 = (x - 1.0) * (x + 1.0);
  const double w = std::sqrt(w2);
  return (1.0 - std::atan(w) / w) / w2;  // arccos(1/x) = atan(√(x^2 − 1))
}

double nfw_g(double x) {
  if (x == 0.0) return 0.0;
  const double t = (1.0 - x) / (1.0 + x);
  if (std::abs(t) < kSeriesLimit) return std::log(0.5 * x) + 2.0 * (1.0 + t * series_s(t)) / (1.0 + x);
  if (x < 1.0) {
    // ln(x/2) + arcosh(1/x)/w with arcosh(1/x) = ln(2/x) + ln((1 + w)/2) and w = √(1 − x^2):
    // the ln(2/x) terms combine to ln(2/x)(1 − w)/w, so small x keeps its digits.
    const double x2 = x * x;
    const double w = std::sqrt((1.0 - x) * (1.0 + x));
    return (log_two_over_x(x) * x2 / (1.0 + w) + std::log1p(-x2 / (2.0 * (1.0 + w)))) / w;
  }
  const double w = std::sqrt((x - 1.0) * (x + 1.0));
  return std::log(0.5 * x) + std::atan(w) / w;
}

double nfw_max_g_over_x() {
  // Golden-section search in ln x; g(x)/x is unimodal (0 at both ends), peak near x = 1.32.
  static const double peak = [] {
    const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
    double a = std::log(0.05), b = std::log(200.0);
    double c = b - phi * (b - a), d = a + phi * (b - a);
    auto f = [](double u) {
      const double x = std::exp(u);
      return nfw_g(x) / x;
    };
    double fc = f(c), fd = f(d);
    for (int i = 0; i < 200 && b - a > 1e-12; ++i) {
      if (fc > fd) {
        b = d, d = c, fd = fc;
        c = b - phi * (b - a), fc = f(c);
      } else {
        a = c, c = d, fc = fd;
        d = a + phi * (b - a), fd = f(d);
      }
    }
    return std::max(fc, fd);
  }();
  return peak;
}

}  // namespace anacal::lensing
