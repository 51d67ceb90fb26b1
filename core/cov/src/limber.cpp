#include "anacal/cov/limber.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

#include "anacal/core/error.h"
#include "anacal/core/threads.h"
#include "anacal/cosmology/integrate.h"

namespace anacal::cov {
namespace {

constexpr double kHubbleDistanceMpcH = 2997.92458;  // c / (100 km/s/Mpc)
constexpr int kNodesPerPanel = 16;

[[noreturn]] void invalid(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg.precision(17);
  msg << "Limber spectra: " << what << " " << rule << " (got " << value << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

// Calls f(z, dz_weight) at the Gauss–Legendre nodes of `panels` equal panels of [a, b].
template <class F>
void for_each_node(double a, double b, int panels, F&& f) {
  const auto& rule = cosmology::gauss_legendre(kNodesPerPanel);
  const double width = (b - a) / panels;
  for (int p = 0; p < panels; ++p) {
    const double lo = a + p * width, half = 0.5 * width, mid = lo + half;
    for (int i = 0; i < kNodesPerPanel; ++i) f(mid + half * rule.nodes[i], half * rule.weights[i]);
  }
}

}  // namespace

LimberSpectra::LimberSpectra(const halo::HaloCosmology& cosmology, const LimberSetup& s)
    : cosmology_(&cosmology), setup_(s) {
  if (!std::isfinite(s.z_source) || s.z_source <= 0) invalid("z_source", s.z_source, "must be finite and > 0");
  if (!std::isfinite(s.z_kappa_min) || s.z_kappa_min < 0 || s.z_kappa_min >= s.z_source)
    invalid("z_kappa_min", s.z_kappa_min, "must be in [0, z_source)");
  if (!std::isfinite(s.z_halo_min) || s.z_halo_min < 0) invalid("z_halo_min", s.z_halo_min, "must be finite and >= 0");
  if (!std::isfinite(s.z_halo_max) || s.z_halo_max <= s.z_halo_min || s.z_halo_max > s.z_source)
    invalid("z_halo_max", s.z_halo_max, "must be in (z_halo_min, z_source]");
  if (s.kappa_panels < 1) invalid("kappa_panels", s.kappa_panels, "must be >= 1");
  if (s.halo_panels < 1) invalid("halo_panels", s.halo_panels, "must be >= 1");

  const double chi_s = cosmology.comoving_distance_mpc_h(s.z_source);
  const double kernel_norm = 1.5 * cosmology.omega_m0() / (kHubbleDistanceMpcH * kHubbleDistanceMpcH);
  // W_κ / χ, finite at χ = 0.
  auto w_over_chi = [&](double z, double chi) { return kernel_norm * (1.0 + z) * (chi_s - chi) / chi_s; };
  auto dchi_dz = [&](double z) { return kHubbleDistanceMpcH / cosmology.efunc(z); };
  auto d2 = [&](double z) {
    const double d = cosmology.growth_factor(z);
    return d * d;
  };

  for_each_node(s.z_kappa_min, s.z_source, s.kappa_panels, [&](double z, double w) {
    const double chi = cosmology.comoving_distance_mpc_h(z), wk = w_over_chi(z, chi);
    kappa_.push_back({chi, w * dchi_dz(z) * wk * wk, d2(z)});
  });
  const double chi1 = cosmology.comoving_distance_mpc_h(s.z_halo_min), chi2 = cosmology.comoving_distance_mpc_h(s.z_halo_max);
  const double volume = (chi2 * chi2 * chi2 - chi1 * chi1 * chi1) / 3.0;
  for_each_node(s.z_halo_min, s.z_halo_max, s.halo_panels, [&](double z, double w) {
    const double chi = cosmology.comoving_distance_mpc_h(z), jac = w * dchi_dz(z), g = d2(z);
    halo_hh_.push_back({chi, jac * chi * chi / (volume * volume), g});
    halo_hk_.push_back({chi, jac * chi * w_over_chi(z, chi) / volume, g});
  });
}

AngularSpectra LimberSpectra::unit_bias(double ell) const {
  if (!std::isfinite(ell) || ell <= 0) invalid("multipole", ell, "must be finite and > 0");
  const halo::HaloCosmology& c = *cosmology_;
  const double norm = c.power_norm(), n_s = c.params().n_s, k_num = ell + 0.5;
  auto power = [&](const Node& node) {
    const double k = k_num / node.chi, t = c.transfer(k);
    return norm * t * t * std::pow(k, n_s) * node.growth2;
  };
  AngularSpectra out;
  for (const Node& n : kappa_) out.kk += n.weight * power(n);
  // hh and hk share the χ nodes: one P per node.
  for (std::size_t i = 0; i < halo_hh_.size(); ++i) {
    const double p = power(halo_hh_[i]);
    out.hh += halo_hh_[i].weight * p;
    out.hk += halo_hk_[i].weight * p;
  }
  return out;
}

AngularSpectra LimberSpectra::at(double ell, double mean_bias) const {
  AngularSpectra s = unit_bias(ell);
  s.hh *= mean_bias * mean_bias;
  s.hk *= mean_bias;
  return s;
}

SpectraTable::SpectraTable(const LimberSpectra& spectra, double ell_min, double ell_max, int points_per_decade,
                           int threads)
    : spectra_(&spectra) {
  if (!(ell_min > 0) || !(ell_max > ell_min) || !std::isfinite(ell_max))
    invalid("table range", ell_max, "needs 0 < ell_min < ell_max");
  if (points_per_decade < 4) invalid("points_per_decade", points_per_decade, "must be >= 4");
  // One extra point each side keeps the 4-point stencil inside the table at both ends.
  step_ = std::log(10.0) / points_per_decade;
  ln_min_ = std::log(ell_min) - step_;
  const int n = static_cast<int>(std::ceil((std::log(ell_max) - std::log(ell_min)) / step_)) + 3;
  ln_kk_.resize(n), ln_hh_.resize(n), ln_hk_.resize(n);
  const int workers = std::max(1, std::min(core::resolve_threads(threads), n));
  auto work = [&](int first) {
    for (int i = first; i < n; i += workers) {
      const AngularSpectra s = spectra.unit_bias(std::exp(ln_min_ + i * step_));
      ln_kk_[i] = std::log(s.kk), ln_hh_[i] = std::log(s.hh), ln_hk_[i] = std::log(s.hk);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& t : pool) t.join();
}

AngularSpectra SpectraTable::unit_bias(double ell) const {
  const double x = (std::log(ell) - ln_min_) / step_;
  const int n = static_cast<int>(ln_kk_.size());
  if (!(x >= 1.0) || x > n - 2.0) return spectra_->unit_bias(ell);
  const int i0 = std::min(static_cast<int>(std::floor(x)) - 1, n - 4);
  const double t = x - i0;  // in [1, 2]
  // Lagrange weights on nodes 0..3 at t.
  const double w0 = -(t - 1) * (t - 2) * (t - 3) / 6.0, w1 = t * (t - 2) * (t - 3) / 2.0,
               w2 = -t * (t - 1) * (t - 3) / 2.0, w3 = t * (t - 1) * (t - 2) / 6.0;
  auto interp = [&](const std::vector<double>& y) {
    return std::exp(w0 * y[i0] + w1 * y[i0 + 1] + w2 * y[i0 + 2] + w3 * y[i0 + 3]);
  };
  return {interp(ln_kk_), interp(ln_hh_), interp(ln_hk_)};
}

}  // namespace anacal::cov
