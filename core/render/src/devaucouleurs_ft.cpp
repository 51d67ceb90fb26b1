#include "anacal/render/devaucouleurs_ft.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <numbers>
#include <vector>

#include "anacal/core/error.h"
#include "quadrature.h"

namespace anacal::render::devaucouleurs {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kGamma8 = 5040.0;  // Gamma(8) = 7!

// Newton on Q(8, z) = target; Q is decreasing with dQ/dz = -e^{-z} z^7/7!.
double solve_upper_gamma8(double target, double z) {
  for (int i = 0; i < 100; ++i) {
    const double f = upper_gamma8(z) - target;
    const double df = -std::exp(-z + 7.0 * std::log(z)) / kGamma8;
    const double step = f / df;
    z -= step;
    if (!(z > 0)) z = 1e-3;
    if (std::abs(step) < 1e-15 * z) break;
  }
  return z;
}

// The series F = sum_j (-1)^j Gamma(8 (j+1))/(Gamma(8) (j!)^2) (k r0/2)^(2j) through j = 3, in
// kappa = k hlr (k r0 = kappa/b^4); exact to 1e-12 for kappa < 1e-3.
double low_k_series(double kappa) {
  const double b4 = std::pow(b(), 4);
  const double x = (kappa / b4) * (kappa / b4);
  const double c2 = -std::tgamma(16.0) / (4.0 * kGamma8);
  const double c4 = std::tgamma(24.0) / (64.0 * kGamma8);
  const double c6 = -std::tgamma(32.0) / (2304.0 * kGamma8);
  return 1.0 + x * (c2 + x * (c4 + x * c6));
}

constexpr double kKappaMin = 1e-3;
constexpr double kKappaMax = 1.2e4;  // beyond the fast table's last knot, 2^13.5 = 11585
// Step in ln kappa. F itself is tabulated (not F kappa^2): at small kappa, 1 - F ~ kappa^2 is then
// represented with an absolute error ~ kappa^2 h^4, which keeps the broad low-k error that moments
// over large boxes amplify far below 1e-10; elsewhere the error is ~1e-9 relative.
constexpr double kStep = 0.02;
// The natural spline's wrong end condition (M = 0) decays by 2 - sqrt(3) per node: 20 extra nodes
// at each end keep it below 1e-11 inside [kKappaMin, kKappaMax].
constexpr int kPad = 20;

// F against ln kappa, with the natural spline's second derivatives.
struct Table {
  double x0 = 0, h = kStep;
  std::vector<double> y, m;

  Table() {
    x0 = std::log(kKappaMin) - kPad * h;
    const int n = static_cast<int>(std::ceil((std::log(kKappaMax) - x0) / h)) + 1 + kPad;
    y.resize(n);
    for (int j = 0; j < n; ++j) {
      const double kappa = std::exp(x0 + j * h);
      y[j] = ft_direct(kappa);
    }
    // Natural cubic spline: M_{j-1} + 4 M_j + M_{j+1} = 6 (y_{j+1} - 2 y_j + y_{j-1})/h^2, M = 0 at
    // both ends (Thomas algorithm).
    m.assign(n, 0.0);
    std::vector<double> c(n, 0.0), d(n, 0.0);
    for (int j = 1; j < n - 1; ++j) {
      const double rhs = 6.0 * (y[j + 1] - 2.0 * y[j] + y[j - 1]) / (h * h);
      const double denom = 4.0 - (j > 1 ? c[j - 1] : 0.0);
      c[j] = 1.0 / denom;
      d[j] = (rhs - (j > 1 ? d[j - 1] : 0.0)) / denom;
    }
    for (int j = n - 2; j >= 1; --j) m[j] = d[j] - c[j] * m[j + 1];
  }

  double eval(double x) const {
    const double u = (x - x0) / h;
    int j = static_cast<int>(u);
    j = std::clamp(j, 0, static_cast<int>(y.size()) - 2);
    const double t = u - j, s = 1.0 - t;
    return s * y[j] + t * y[j + 1] + (h * h / 6.0) * ((s * s * s - s) * m[j] + (t * t * t - t) * m[j + 1]);
  }
  double slope(double x) const {  // dF/dx
    const double u = (x - x0) / h;
    int j = static_cast<int>(u);
    j = std::clamp(j, 0, static_cast<int>(y.size()) - 2);
    const double t = u - j, s = 1.0 - t;
    return (y[j + 1] - y[j]) / h + (h / 6.0) * ((1.0 - 3.0 * s * s) * m[j] + (3.0 * t * t - 1.0) * m[j + 1]);
  }
};

const Table& table() {
  static const Table t;  // built once, thread-safe (C++11 magic statics)
  return t;
}

// The fast evaluator in q = kappa^2: cubic Hermite pieces between knots 1/128 of an octave of q
// apart, found from q's exponent and top mantissa bits (no logarithm per point). Values and
// slopes at the knots come from the log-kappa spline (the series below it); the Hermite error
// (steps < 1/256 in ln kappa) is < 1e-9 relative everywhere (193 KB of coefficients).
constexpr int kOctaveMin = -20, kOctaveMax = 27;  // q in [2^-20, 2^27)
constexpr int kPieceBits = 7, kPerOctave = 1 << kPieceBits, kFractionBits = 52 - kPieceBits;
constexpr double kFractionScale = 1.0 / static_cast<double>(std::uint64_t{1} << kFractionBits);
constexpr double kQMin = 0x1p-20, kQMax = 0x1p27;

// F and dF/dq at q = kappa^2 from the accurate representation.
void value_and_slope(double q, double& f, double& df) {
  const double kappa = std::sqrt(q);
  if (kappa < kKappaMin) {
    const double b8 = std::pow(b(), 8);
    const double c2 = -std::tgamma(16.0) / (4.0 * kGamma8) / b8;
    const double c4 = std::tgamma(24.0) / (64.0 * kGamma8) / (b8 * b8);
    const double c6 = -std::tgamma(32.0) / (2304.0 * kGamma8) / (b8 * b8 * b8);
    f = 1.0 + q * (c2 + q * (c4 + q * c6));
    df = c2 + q * (2.0 * c4 + q * 3.0 * c6);
  } else if (kappa > kKappaMax) {
    const double fmax = table().eval(std::log(kKappaMax));
    f = fmax * std::pow(kKappaMax * kKappaMax / q, 1.125);
    df = -1.125 * f / q;
  } else {
    const double x = std::log(kappa);
    f = table().eval(x);
    df = table().slope(x) / (2.0 * q);  // dx/dq = 1/(2 q)
  }
}

struct FastTable {
  std::vector<double> coef;  // 4 per piece: F = c0 + t (c1 + t (c2 + t c3)), t in [0, 1)

  FastTable() {
    const int pieces = (kOctaveMax - kOctaveMin) * kPerOctave;
    coef.resize(static_cast<std::size_t>(pieces) * 4);
    for (int p = 0; p < pieces; ++p) {
      const int octave = kOctaveMin + p / kPerOctave, j = p % kPerOctave;
      const double q0 = std::ldexp(1.0 + static_cast<double>(j) / kPerOctave, octave);
      const double q1 = std::ldexp(1.0 + static_cast<double>(j + 1) / kPerOctave, octave);
      const double dq = q1 - q0;
      double f0, d0, f1, d1;
      value_and_slope(q0, f0, d0);
      value_and_slope(q1, f1, d1);
      double* c = coef.data() + 4 * static_cast<std::size_t>(p);
      c[0] = f0;
      c[1] = dq * d0;
      c[2] = 3.0 * (f1 - f0) - dq * (2.0 * d0 + d1);
      c[3] = 2.0 * (f0 - f1) + dq * (d0 + d1);
    }
  }
};

const FastTable& fast_table() {
  static const FastTable t;
  return t;
}

}  // namespace

double b() {
  // Ciotti & Bertin's expansion b ~ 2n - 1/3 + 4/(405 n) + ... as the start for n = 4.
  static const double value = [] {
    const double z0 = 8.0 - 1.0 / 3.0 + 4.0 / (405.0 * 4.0);
    return solve_upper_gamma8(0.5, z0);
  }();
  return value;
}

double upper_gamma8(double z) {
  if (z <= 0) return 1.0;
  double term = 1.0, sum = 1.0;
  for (int k = 1; k < 8; ++k) {
    term *= z / k;
    sum += term;
  }
  return std::exp(-z) * sum;
}

double missing_flux_radius(double missing) {
  if (!(missing > 0 && missing < 1)) {
    core::fail(core::ErrorCode::kInvalidArgument,
               "de Vaucouleurs: missing flux fraction must be in (0, 1), got " + std::to_string(missing));
  }
  // Start beyond the mean (8) by a few standard deviations (sqrt 8).
  const double z = solve_upper_gamma8(missing, 8.0 + 3.0 * std::sqrt(8.0) * std::max(1.0, -std::log10(missing) / 2.3));
  return std::pow(z / b(), 4);
}

double ft_direct(double kappa) {
  kappa = std::abs(kappa);
  if (kappa == 0) return 1.0;
  static const detail::GaussLegendreRule rule = detail::gauss_legendre(12);
  const double bb = b();
  const double a = bb * std::cos(kPi / 8.0), c = bb * std::sin(kPi / 8.0);
  const auto integrand = [&](double s) {
    const double s2 = s * s, s4 = s2 * s2;
    const double x = kappa * s4;
    if (x > 750.0) return 0.0;  // K0 < e^-750
    return s4 * s2 * s * std::exp(-a * s) * std::sin(c * s) * std::cyl_bessel_k(0.0, x);
  };
  // Beyond s = 9 the factor s^7 e^{-a s} is < 1e-18 of its peak; K0 cuts earlier at large kappa.
  const double s_max = std::min(9.0, std::pow(750.0 / kappa, 0.25));
  // Fixed composite rule: 14 geometric pieces (ratio 0.6) resolve the small-s scale
  // kappa^(-1/4) of K0 and its log singularity, 8 even pieces the rest; 264 nodes agree with a
  // 4x denser rule to < 3e-11 for every kappa in [1e-3, 2e4].
  std::vector<double> breaks{0.0};
  for (int i = 14; i >= 1; --i) breaks.push_back(s_max * std::pow(0.6, i));
  for (int i = 1; i <= 8; ++i) breaks.push_back(s_max * (0.4 + 0.6 * i / 8.0));
  std::sort(breaks.begin(), breaks.end());
  double sum = 0;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) sum += detail::apply_rule(rule, integrand, breaks[i], breaks[i + 1]);
  return 2.0 * std::pow(bb, 8) / (kPi * kGamma8) * sum;
}

double ft(double kappa) {
  kappa = std::abs(kappa);
  if (kappa < kKappaMin) return low_k_series(kappa);
  const Table& t = table();
  if (kappa > kKappaMax) {
    return t.eval(std::log(kKappaMax)) * std::pow(kKappaMax / kappa, 2.25);
  }
  return t.eval(std::log(kappa));
}

double ft_ksq(double q) {
  if (!(q >= kQMin)) return q > 0 ? low_k_series(std::sqrt(q)) : 1.0;
  if (q >= kQMax) {
    double f, df;
    value_and_slope(q, f, df);
    return f;
  }
  static const double* const coef = fast_table().coef.data();
  const auto bits = std::bit_cast<std::uint64_t>(q);
  const int octave = static_cast<int>(bits >> 52) - 1023;
  const auto j = static_cast<int>((bits >> kFractionBits) & (kPerOctave - 1));
  const double t = static_cast<double>(bits & ((std::uint64_t{1} << kFractionBits) - 1)) * kFractionScale;
  const double* c = coef + 4 * ((octave - kOctaveMin) * kPerOctave + j);
  return c[0] + t * (c[1] + t * (c[2] + t * c[3]));
}

void add_ft_ksq(const double* q, int n, double scale, double* out) {
  const double* const coef = fast_table().coef.data();
  for (int i = 0; i < n; ++i) {
    const double v = q[i];
    if (!(v >= kQMin && v < kQMax)) {
      out[i] += scale * ft_ksq(v);
      continue;
    }
    const auto bits = std::bit_cast<std::uint64_t>(v);
    const int octave = static_cast<int>(bits >> 52) - 1023;
    const auto j = static_cast<int>((bits >> kFractionBits) & (kPerOctave - 1));
    const double t = static_cast<double>(bits & ((std::uint64_t{1} << kFractionBits) - 1)) * kFractionScale;
    const double* c = coef + 4 * ((octave - kOctaveMin) * kPerOctave + j);
    out[i] += scale * (c[0] + t * (c[1] + t * (c[2] + t * c[3])));
  }
}

TableInfo table_info() {
  const Table& t = table();
  return {kKappaMin, kKappaMax, t.h, static_cast<int>(t.y.size())};
}

}  // namespace anacal::render::devaucouleurs
