#include "anacal/render/profiles.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <sstream>
#include <tuple>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/render/devaucouleurs_ft.h"

namespace anacal::render {
namespace {

using core::ErrorCode;
constexpr double kPi = std::numbers::pi;

void check_size(double hlr, double flux, const char* who) {
  if (!std::isfinite(hlr) || !(hlr > 0) || !std::isfinite(flux)) {
    std::ostringstream msg;
    msg << who << ": half-light radius must be finite and > 0 and flux finite, got hlr = " << hlr
        << ", flux = " << flux;
    core::fail(ErrorCode::kInvalidArgument, msg.str());
  }
}

// GalSim's per-GSParams Sersic numbers, computed once per distinct GSParams.
struct DevNumbers {
  double maxk_r0 = 0, stepk_r0 = 0, ksq_min = 0;
};

DevNumbers dev_numbers(const GSParams& g) {
  using Key = std::tuple<double, double, double, double>;
  static std::mutex mutex;
  static std::vector<std::pair<Key, DevNumbers>> cache;
  const Key key{g.folding_threshold, g.maxk_threshold, g.kvalue_accuracy, g.stepk_minimum_hlr};
  {
    std::lock_guard lock(mutex);
    for (const auto& [k, v] : cache)
      if (k == key) return v;
  }
  if (!(g.kvalue_accuracy > 0 && g.kvalue_accuracy < 1) || !(g.maxk_threshold > 0 && g.maxk_threshold < 1) ||
      !(g.folding_threshold > 0 && g.folding_threshold < 1)) {
    core::fail(ErrorCode::kInvalidArgument, "DeVaucouleurs: gsparams thresholds must be in (0, 1)");
  }
  const double b4 = std::pow(devaucouleurs::b(), 4);
  const double gamma8 = std::tgamma(8.0);
  const double kderiv6 = std::tgamma(32.0) / (2304.0 * gamma8);
  const double kmin = std::pow(g.kvalue_accuracy / kderiv6, 1.0 / 6.0);
  DevNumbers n;
  n.ksq_min = kmin * kmin;
  // GalSim tabulates on ln k r0 = ln kmin - 0.001 + j dlogk and keeps the last k with
  // F > maxk_threshold, then steps once more.
  const double dlogk = std::sqrt(std::sqrt(g.kvalue_accuracy / 10.0));
  double maxk = kmin;
  for (double logk = std::log(kmin) - 0.001; logk < std::log(500.0); logk += dlogk) {
    const double k = std::exp(logk);
    if (std::abs(devaucouleurs::ft(k * b4)) > g.maxk_threshold) maxk = k;
    else break;  // F decreases monotonically
  }
  n.maxk_r0 = maxk * std::exp(dlogk);
  const double r_fold = devaucouleurs::missing_flux_radius(g.folding_threshold) * b4;
  n.stepk_r0 = kPi / std::max(r_fold, g.stepk_minimum_hlr * b4);
  std::lock_guard lock(mutex);
  cache.emplace_back(key, n);
  return n;
}

}  // namespace

KProfilePtr as_kprofile(std::shared_ptr<const psf::Profile> profile) {
  if (!profile) core::fail(ErrorCode::kInvalidArgument, "as_kprofile: null profile");
  return profile;
}

// --- Exponential

Exponential::Exponential(double half_light_radius, double flux, const GSParams& gsparams)
    : Profile(gsparams), hlr_(half_light_radius), flux_(flux) {
  check_size(half_light_radius, flux, "Exponential");
  r0_ = hlr_ / kHlrOverR0;
  const double inv_r0 = 1.0 / r0_;
  ksq_max_ = std::pow(gsparams.kvalue_accuracy, -1.0 / 1.5) - 1.0;
  maxk_ = std::pow(gsparams.maxk_threshold, -1.0 / 3.0) * inv_r0;
  // (1 + R) e^{-R} = folding_threshold by R <- ln(1 + R) - ln x, three steps from R = -ln x.
  const double logx = std::log(gsparams.folding_threshold);
  double r = -logx;
  for (int i = 0; i < 3; ++i) r = std::log(1.0 + r) - logx;
  r = std::max(r, gsparams.stepk_minimum_hlr * kHlrOverR0);
  stepk_ = kPi / r * inv_r0;
}

std::complex<double> Exponential::kvalue(double kx, double ky) const {
  const double x = kx * r0_, y = ky * r0_;
  const double ksq = x * x + y * y;
  if (ksq > ksq_max_) return 0.0;
  const double t = 1.0 + ksq;
  return flux_ / (t * std::sqrt(t));
}

void Exponential::add_k_real(const KLine& line, double scale, double* out) const {
  const double kx0 = line.kx0 * r0_, ky0 = line.ky0 * r0_, dkx = line.dkx * r0_, dky = line.dky * r0_;
  const double f = scale * flux_;
  const double ksq_max = ksq_max_;
  for (int i = 0; i < line.n; ++i) {  // branch-free, so it vectorises (with -fno-math-errno)
    const double x = kx0 + i * dkx, y = ky0 + i * dky;
    const double ksq = x * x + y * y;
    const double t = 1.0 + ksq;
    const double v = f / (t * std::sqrt(t));
    out[i] += ksq > ksq_max ? 0.0 : v;
  }
}

void Exponential::add_k(const KLine& line, double scale, std::complex<double>* out) const {
  std::vector<double> re(static_cast<std::size_t>(line.n), 0.0);
  add_k_real(line, scale, re.data());
  for (int i = 0; i < line.n; ++i) out[i] += re[i];
}

double Exponential::xvalue(double x, double y) const {
  return flux_ / (2.0 * kPi * r0_ * r0_) * std::exp(-std::hypot(x, y) / r0_);
}

std::string Exponential::describe() const {
  return "exponential hlr=" + core::format_significant(hlr_, 10) + " flux=" + core::format_significant(flux_, 10);
}

// --- de Vaucouleurs

DeVaucouleurs::DeVaucouleurs(double half_light_radius, double flux, const GSParams& gsparams)
    : Profile(gsparams), hlr_(half_light_radius), flux_(flux) {
  check_size(half_light_radius, flux, "DeVaucouleurs");
  r0_ = hlr_ / std::pow(devaucouleurs::b(), 4);
  b8_ = std::pow(devaucouleurs::b(), 8);
  const DevNumbers n = dev_numbers(gsparams);
  const double gamma8 = std::tgamma(8.0);
  kderiv2_ = -std::tgamma(16.0) / (4.0 * gamma8);
  kderiv4_ = std::tgamma(24.0) / (64.0 * gamma8);
  ksq_min_ = n.ksq_min;
  const double inv_r0 = 1.0 / r0_;
  maxk_ = n.maxk_r0 * inv_r0;
  stepk_ = n.stepk_r0 * inv_r0;
}

double DeVaucouleurs::unit_kvalue_r0sq(double ksq) const {
  if (ksq < ksq_min_) return 1.0 + ksq * (kderiv2_ + ksq * kderiv4_);
  return devaucouleurs::ft_ksq(ksq * b8_);
}

std::complex<double> DeVaucouleurs::kvalue(double kx, double ky) const {
  const double x = kx * r0_, y = ky * r0_;
  return flux_ * unit_kvalue_r0sq(x * x + y * y);
}

void DeVaucouleurs::add_k_real(const KLine& line, double scale, double* out) const {
  const double kx0 = line.kx0 * r0_, ky0 = line.ky0 * r0_, dkx = line.dkx * r0_, dky = line.dky * r0_;
  const double f = scale * flux_;
  thread_local std::vector<double> q;
  q.resize(static_cast<std::size_t>(line.n));
  bool low_k = false;
  for (int i = 0; i < line.n; ++i) {
    const double x = kx0 + i * dkx, y = ky0 + i * dky;
    const double ksq = x * x + y * y;
    low_k = low_k || ksq < ksq_min_;
    q[i] = ksq * b8_;
  }
  devaucouleurs::add_ft_ksq(q.data(), line.n, f, out);
  if (!low_k) return;
  // GalSim's quartic series where it applies (the few points next to k = 0).
  for (int i = 0; i < line.n; ++i) {
    const double ksq = q[i] / b8_;
    if (ksq < ksq_min_) out[i] += f * (unit_kvalue_r0sq(ksq) - devaucouleurs::ft_ksq(q[i]));
  }
}

void DeVaucouleurs::add_k(const KLine& line, double scale, std::complex<double>* out) const {
  std::vector<double> re(static_cast<std::size_t>(line.n), 0.0);
  add_k_real(line, scale, re.data());
  for (int i = 0; i < line.n; ++i) out[i] += re[i];
}

double DeVaucouleurs::xvalue(double x, double y) const {
  const double rr = std::hypot(x, y) / r0_;
  return flux_ / (2.0 * kPi * 4.0 * std::tgamma(8.0) * r0_ * r0_) * std::exp(-std::sqrt(std::sqrt(rr)));
}

std::string DeVaucouleurs::describe() const {
  return "devaucouleurs hlr=" + core::format_significant(hlr_, 10) + " flux=" + core::format_significant(flux_, 10);
}

// --- Sum

Sum::Sum(std::vector<KProfilePtr> components, const GSParams& gsparams)
    : Profile(gsparams), components_(std::move(components)) {
  if (components_.empty()) core::fail(ErrorCode::kInvalidArgument, "Sum: needs at least one component");
  maxk_ = 0;
  stepk_ = 0;
  for (std::size_t i = 0; i < components_.size(); ++i) {
    const auto& c = components_[i];
    if (!c) core::fail(ErrorCode::kInvalidArgument, "Sum: null component");
    flux_ += c->flux();
    maxk_ = std::max(maxk_, c->maxk());
    stepk_ = i == 0 ? c->stepk() : std::min(stepk_, c->stepk());
    analytic_x_ = analytic_x_ && c->analytic_x();
    real_k_ = real_k_ && c->real_k();
  }
}

std::complex<double> Sum::kvalue(double kx, double ky) const {
  std::complex<double> v = 0;
  for (const auto& c : components_) v += c->kvalue(kx, ky);
  return v;
}

double Sum::xvalue(double x, double y) const {
  double v = 0;
  for (const auto& c : components_) v += c->xvalue(x, y);
  return v;
}

void Sum::add_k_real(const KLine& line, double scale, double* out) const {
  for (const auto& c : components_) c->add_k_real(line, scale, out);
}

void Sum::add_k(const KLine& line, double scale, std::complex<double>* out) const {
  for (const auto& c : components_) c->add_k(line, scale, out);
}

std::string Sum::describe() const {
  std::string s = "sum(";
  for (std::size_t i = 0; i < components_.size(); ++i) s += (i ? ", " : "") + components_[i]->describe();
  return s + ")";
}

// --- Transform

Transform::Transform(KProfilePtr original, const Jacobian& jacobian, double offset_x, double offset_y, double flux_ratio)
    : Profile(original ? original->gsparams() : GSParams{}),
      original_(std::move(original)),
      jac_(jacobian),
      dx_(offset_x),
      dy_(offset_y),
      flux_ratio_(flux_ratio) {
  if (!original_) core::fail(ErrorCode::kInvalidArgument, "Transform: null profile");
  const double det = jac_.det();
  if (!std::isfinite(det) || det == 0 || !std::isfinite(dx_) || !std::isfinite(dy_) || !std::isfinite(flux_ratio_)) {
    core::fail(ErrorCode::kInvalidArgument, "Transform: the Jacobian must be finite and invertible, the offset and flux ratio finite");
  }
  inv_ = {jac_.d / det, -jac_.b / det, -jac_.c / det, jac_.a / det};
  flux_scale_ = flux_ratio_ * std::abs(det);
  flux_ = flux_scale_ * original_->flux();
  const SingularValues sv = singular_values(jac_);
  maxk_ = original_->maxk() / sv.minor;
  stepk_ = original_->stepk() / sv.major;
  if (dx_ != 0.0 || dy_ != 0.0) stepk_ = kPi / (kPi / stepk_ + std::hypot(dx_, dy_));
  real_k_ = original_->real_k() && dx_ == 0.0 && dy_ == 0.0;
}

KLine Transform::mapped(const KLine& l) const {
  // J^T k: (a kx + c ky, b kx + d ky); a line stays a line.
  return {jac_.a * l.kx0 + jac_.c * l.ky0, jac_.b * l.kx0 + jac_.d * l.ky0, jac_.a * l.dkx + jac_.c * l.dky,
          jac_.b * l.dkx + jac_.d * l.dky, l.n};
}

std::complex<double> Transform::kvalue(double kx, double ky) const {
  std::complex<double> v = flux_scale_ * original_->kvalue(jac_.a * kx + jac_.c * ky, jac_.b * kx + jac_.d * ky);
  if (dx_ != 0.0 || dy_ != 0.0) v *= std::polar(1.0, -(kx * dx_ + ky * dy_));
  return v;
}

double Transform::xvalue(double x, double y) const {
  const double u = x - dx_, v = y - dy_;
  return flux_ratio_ * original_->xvalue(inv_.a * u + inv_.b * v, inv_.c * u + inv_.d * v);
}

void Transform::add_k_real(const KLine& line, double scale, double* out) const {
  if (!real_k_) core::fail(ErrorCode::kInternal, "Transform::add_k_real on a shifted or complex profile");
  original_->add_k_real(mapped(line), scale * flux_scale_, out);
}

void Transform::add_k(const KLine& line, double scale, std::complex<double>* out) const {
  if (dx_ == 0.0 && dy_ == 0.0) {
    original_->add_k(mapped(line), scale * flux_scale_, out);
    return;
  }
  std::vector<std::complex<double>> tmp(static_cast<std::size_t>(line.n));
  original_->add_k(mapped(line), flux_scale_, tmp.data());
  for (int i = 0; i < line.n; ++i) {
    const double kx = line.kx0 + i * line.dkx, ky = line.ky0 + i * line.dky;
    out[i] += scale * tmp[i] * std::polar(1.0, -(kx * dx_ + ky * dy_));
  }
}

std::string Transform::describe() const {
  std::ostringstream out;
  out.precision(10);
  out << "transform(" << original_->describe() << ", J=[[" << jac_.a << ", " << jac_.b << "], [" << jac_.c << ", "
      << jac_.d << "]]";
  if (dx_ != 0.0 || dy_ != 0.0) out << ", offset=(" << dx_ << ", " << dy_ << ")";
  if (flux_ratio_ != 1.0) out << ", flux_ratio=" << flux_ratio_;
  return out.str() + ")";
}

KProfilePtr transform(KProfilePtr profile, const Jacobian& j, double offset_x, double offset_y, double flux_ratio) {
  if (auto t = std::dynamic_pointer_cast<const Transform>(profile)) {
    const Jacobian& j1 = t->jacobian();
    const double ox = j.a * t->offset_x() + j.b * t->offset_y() + offset_x;
    const double oy = j.c * t->offset_x() + j.d * t->offset_y() + offset_y;
    return std::make_shared<Transform>(t->original(), j * j1, ox, oy, t->flux_ratio() * flux_ratio);
  }
  return std::make_shared<Transform>(std::move(profile), j, offset_x, offset_y, flux_ratio);
}

KProfilePtr shear(KProfilePtr profile, double g1, double g2) { return transform(std::move(profile), shear_matrix(g1, g2)); }

KProfilePtr lens(KProfilePtr profile, double g1, double g2, double mu) {
  return transform(std::move(profile), lens_matrix(g1, g2, mu));
}

// --- Convolution

Convolution::Convolution(std::vector<KProfilePtr> factors, const GSParams& gsparams)
    : Profile(gsparams), factors_(std::move(factors)) {
  if (factors_.empty()) core::fail(ErrorCode::kInvalidArgument, "Convolution: needs at least one factor");
  double inv_stepk_sq = 0;
  for (std::size_t i = 0; i < factors_.size(); ++i) {
    const auto& f = factors_[i];
    if (!f) core::fail(ErrorCode::kInvalidArgument, "Convolution: null factor");
    flux_ *= f->flux();
    maxk_ = i == 0 ? f->maxk() : std::min(maxk_, f->maxk());
    inv_stepk_sq += 1.0 / (f->stepk() * f->stepk());
    real_k_ = real_k_ && f->real_k();
  }
  stepk_ = std::pow(inv_stepk_sq, -0.5);
}

std::complex<double> Convolution::kvalue(double kx, double ky) const {
  std::complex<double> v = 1.0;
  for (const auto& f : factors_) v *= f->kvalue(kx, ky);
  return v;
}

void Convolution::add_k_real(const KLine& line, double scale, double* out) const {
  const auto n = static_cast<std::size_t>(line.n);
  std::vector<double> product(n, 0.0), factor(n);
  factors_[0]->add_k_real(line, 1.0, product.data());
  for (std::size_t f = 1; f < factors_.size(); ++f) {
    std::fill(factor.begin(), factor.end(), 0.0);
    factors_[f]->add_k_real(line, 1.0, factor.data());
    for (std::size_t i = 0; i < n; ++i) product[i] *= factor[i];
  }
  for (std::size_t i = 0; i < n; ++i) out[i] += scale * product[i];
}

void Convolution::add_k(const KLine& line, double scale, std::complex<double>* out) const {
  const auto n = static_cast<std::size_t>(line.n);
  std::vector<std::complex<double>> product(n), factor(n);
  factors_[0]->add_k(line, 1.0, product.data());
  for (std::size_t f = 1; f < factors_.size(); ++f) {
    std::fill(factor.begin(), factor.end(), std::complex<double>{});
    factors_[f]->add_k(line, 1.0, factor.data());
    for (std::size_t i = 0; i < n; ++i) product[i] *= factor[i];
  }
  for (std::size_t i = 0; i < n; ++i) out[i] += scale * product[i];
}

std::string Convolution::describe() const {
  std::string s = "convolve(";
  for (std::size_t i = 0; i < factors_.size(); ++i) s += (i ? ", " : "") + factors_[i]->describe();
  return s + ")";
}

}  // namespace anacal::render
