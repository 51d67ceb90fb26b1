#include "colossus_sigma.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace anacal::halo::detail {
namespace {

// QUADPACK dqk21: Kronrod nodes (the odd ones are the 10-point Gauss nodes) and weights.
constexpr double kXgk[11] = {0.995657163025808080735527280689003, 0.973906528517171720077964012084452,
                             0.930157491355708226001207180059508, 0.865063366688984510732096688423493,
                             0.780817726586416897063717578345042, 0.679409568299024406234327365114874,
                             0.562757134668604683339000099272694, 0.433395394129247190799265943165784,
                             0.294392862701460198131126603103866, 0.148874338981631210884826001129720,
                             0.0};
constexpr double kWgk[11] = {0.011694638867371874278064396062192, 0.032558162307964727478818972459390,
                             0.054755896574351996031381300244580, 0.075039674810919952767043140916190,
                             0.093125454583697605535065465083366, 0.109387158802297641899210590325805,
                             0.123491976262065851077208797057700, 0.134709217311473325928054001771707,
                             0.142775938577060080797094273138717, 0.147739104901338491374841515972068,
                             0.149445554002916905664936468389821};
constexpr double kWg[5] = {0.066671344308688137593568809893332, 0.149451349150580593145776339657697,
                           0.219086362515982043995534934228163, 0.269266719309996355091226921569469,
                           0.295524224714752870173892994651338};
constexpr double kEpmach = 2.220446049250313e-16;
constexpr double kUflow = 2.2250738585072014e-308;

struct Gk21 {
  double result, abserr, resabs, resasc;
};

Gk21 gk21(const std::function<double(double)>& f, double a, double b) {
  const double centr = 0.5 * (a + b), hlgth = 0.5 * (b - a), dhlgth = std::abs(hlgth);
  const double fc = f(centr);
  double resg = 0.0, resk = kWgk[10] * fc, resabs = std::abs(resk);
  double fv1[10], fv2[10];
  for (int j = 0; j < 5; ++j) {
    const int jtw = 2 * j + 1;
    const double absc = hlgth * kXgk[jtw], f1 = f(centr - absc), f2 = f(centr + absc);
    fv1[jtw] = f1, fv2[jtw] = f2;
    resg += kWg[j] * (f1 + f2);
    resk += kWgk[jtw] * (f1 + f2);
    resabs += kWgk[jtw] * (std::abs(f1) + std::abs(f2));
  }
  for (int j = 0; j < 5; ++j) {
    const int jtwm1 = 2 * j;
    const double absc = hlgth * kXgk[jtwm1], f1 = f(centr - absc), f2 = f(centr + absc);
    fv1[jtwm1] = f1, fv2[jtwm1] = f2;
    resk += kWgk[jtwm1] * (f1 + f2);
    resabs += kWgk[jtwm1] * (std::abs(f1) + std::abs(f2));
  }
  const double reskh = resk * 0.5;
  double resasc = kWgk[10] * std::abs(fc - reskh);
  for (int j = 0; j < 10; ++j) resasc += kWgk[j] * (std::abs(fv1[j] - reskh) + std::abs(fv2[j] - reskh));
  Gk21 out{resk * hlgth, std::abs((resk - resg) * hlgth), resabs * dhlgth, resasc * dhlgth};
  if (out.resasc != 0.0 && out.abserr != 0.0) out.abserr = out.resasc * std::min(1.0, std::pow(200.0 * out.abserr / out.resasc, 1.5));
  if (out.resabs > kUflow / (50.0 * kEpmach)) out.abserr = std::max(kEpmach * 50.0 * out.resabs, out.abserr);
  return out;
}

}  // namespace

double quadpack_gk21(const std::function<double(double)>& f, double a, double b, double epsrel, int limit) {
  const Gk21 first = gk21(f, a, b);
  if ((first.abserr <= epsrel * std::abs(first.result) && first.abserr != first.resasc) || first.abserr == 0.0)
    return first.result;
  struct Interval {
    double a, b, result, error;
  };
  std::vector<Interval> list{{a, b, first.result, first.abserr}};
  double area = first.result, errsum = first.abserr;
  while (static_cast<int>(list.size()) < limit) {
    std::size_t worst = 0;
    for (std::size_t i = 1; i < list.size(); ++i)
      if (list[i].error > list[worst].error) worst = i;
    const Interval w = list[worst];
    const double mid = 0.5 * (w.a + w.b);
    const Gk21 left = gk21(f, w.a, mid), right = gk21(f, mid, w.b);
    area += left.result + right.result - w.result;
    errsum += left.abserr + right.abserr - w.error;
    list[worst] = {w.a, mid, left.result, left.abserr};
    list.push_back({mid, w.b, right.result, right.abserr});
    if (errsum <= epsrel * std::abs(area)) break;
  }
  double sum = 0.0;  // dqagse re-sums the list at the end
  for (const Interval& i : list) sum += i.result;
  return sum;
}

double colossus_sigma(double r, const std::function<double(double)>& p) {
  auto window = [](double x) { return x < 1e-3 ? 1.0 : 3.0 / (x * x * x) * (std::sin(x) - x * std::cos(x)); };
  auto integrand = [&](double lnk) {
    const double k = std::exp(lnk), w = window(k * r);
    return p(k) * w * w * k * k * k;
  };
  // Test grid np.arange(ln k_min, ln k_max, 2) with colossus' k_min = max(1e-20·1.0001, 1e-7) and
  // k_max = min(1e20·0.9999, 1e25).
  const double start = std::log(1e-7), stop = std::log(1e20 * 0.9999);
  const int n = static_cast<int>(std::ceil((stop - start) / 2.0));
  std::vector<double> lk(n), value(n);
  for (int i = 0; i < n; ++i) lk[i] = start + 2.0 * i, value[i] = integrand(lk[i]);
  const double threshold = *std::max_element(value.begin(), value.end()) * 1e-6;
  int lo = 0, hi = n - 1;
  while (lo < n - 2 && value[lo + 1] < threshold) ++lo;
  while (hi > 1 && value[hi - 1] < threshold) --hi;
  const double s2 = quadpack_gk21(integrand, lk[lo], lk[hi], 3e-3, 100);
  return std::sqrt(s2 / (2.0 * std::numbers::pi * std::numbers::pi));
}

}  // namespace anacal::halo::detail
