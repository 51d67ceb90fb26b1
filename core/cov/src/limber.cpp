#include "anacal/cov/limber.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"
#include "anacal/core/threads.h"
#include "anacal/cosmology/integrate.h"

namespace anacal::cov {
namespace {

constexpr double kHubbleDistanceMpcH = 2997.92458;  // c / (100 km/s/Mpc)
constexpr int kNodesPerPanel = 16;

[[noreturn]] void invalid(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg << "Limber spectra: " << what << " " << rule << " (got " << core::format_shortest(value) << ")";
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

double LimberSpectra::kappa_kappa(double ell) const {
  if (!std::isfinite(ell) || ell <= 0) invalid("multipole", ell, "must be finite and > 0");
  double kk = 0.0;
  for (const Node& n : kappa_) kk += n.weight * power(n, ell + 0.5);
  return kk;
}

AngularSpectra LimberSpectra::halo_unit_bias(double ell) const {
  if (!std::isfinite(ell) || ell <= 0) invalid("multipole", ell, "must be finite and > 0");
  AngularSpectra out;
  // hh and hk share the χ nodes: one P per node.
  for (std::size_t i = 0; i < halo_hh_.size(); ++i) {
    const double p = power(halo_hh_[i], ell + 0.5);
    out.hh += halo_hh_[i].weight * p;
    out.hk += halo_hk_[i].weight * p;
  }
  return out;
}

double LimberSpectra::power(const Node& node, double ell_half) const {
  // P(k, z) with D(z)² cached per node.
  const halo::LinearPowerSpectrum& p = cosmology_->power_spectrum();
  const double k = ell_half / node.chi, t = p.transfer(k);
  return p.norm() * t * t * std::pow(k, p.n_s()) * node.growth2;
}

AngularSpectra LimberSpectra::unit_bias(double ell) const {
  AngularSpectra s = halo_unit_bias(ell);
  s.kk = kappa_kappa(ell);
  return s;
}

AngularSpectra LimberSpectra::at(double ell, double mean_bias) const {
  AngularSpectra s = unit_bias(ell);
  s.hh *= mean_bias * mean_bias;
  s.hk *= mean_bias;
  return s;
}

namespace {

// Calls f(i, ℓ_i) for i in [0, n), round-robin over `workers` threads.
template <class F>
void parallel_points(int n, int threads, F&& f) {
  const int workers = std::max(1, std::min(core::resolve_threads(threads), n));
  auto work = [&](int first) {
    for (int i = first; i < n; i += workers) f(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& t : pool) t.join();
}

}  // namespace

SpectraTable::SpectraTable(const LimberSpectra& spectra, double ell_min, double ell_max, int halo_ppd, int kappa_ppd,
                           int threads)
    : spectra_(&spectra) {
  if (!(ell_min > 0) || !(ell_max > ell_min) || !std::isfinite(ell_max))
    invalid("table range", ell_max, "needs 0 < ell_min < ell_max");
  if (halo_ppd < 4) invalid("halo points per decade", halo_ppd, "must be >= 4");
  if (kappa_ppd < 4) invalid("kappa points per decade", kappa_ppd, "must be >= 4");
  // One extra point each side keeps the 4-point stencil inside the table at both ends.
  auto layout = [&](Grid& g, int ppd) {
    g.step = std::log(10.0) / ppd;
    g.ln_min = std::log(ell_min) - g.step;
    return static_cast<int>(std::ceil((std::log(ell_max) - std::log(ell_min)) / g.step)) + 3;
  };
  const int nk = layout(kappa_, kappa_ppd), nh = layout(halo_, halo_ppd);
  kappa_.a.resize(nk);
  halo_.a.resize(nh), halo_.b.resize(nh);
  // One pool over both grids: the κκ points cost ~5x the halo points.
  parallel_points(nk + nh, threads, [&](int i) {
    if (i < nk) {
      kappa_.a[i] = std::log(spectra.kappa_kappa(std::exp(kappa_.ln_min + i * kappa_.step)));
    } else {
      const int j = i - nk;
      const AngularSpectra s = spectra.halo_unit_bias(std::exp(halo_.ln_min + j * halo_.step));
      halo_.a[j] = std::log(s.hh), halo_.b[j] = std::log(s.hk);
    }
  });
}

bool SpectraTable::Grid::stencil(double ln_ell, int& i0, double w[4]) const {
  const double x = (ln_ell - ln_min) / step;
  const int n = static_cast<int>(a.size());
  if (!(x >= 1.0) || x > n - 2.0) return false;
  i0 = std::min(static_cast<int>(std::floor(x)) - 1, n - 4);
  const double t = x - i0;  // in [1, 2]
  w[0] = -(t - 1) * (t - 2) * (t - 3) / 6.0, w[1] = t * (t - 2) * (t - 3) / 2.0;
  w[2] = -t * (t - 1) * (t - 3) / 2.0, w[3] = t * (t - 1) * (t - 2) / 6.0;
  return true;
}

AngularSpectra SpectraTable::unit_bias(double ell) const {
  const double ln_ell = std::log(ell);
  int i0 = 0;
  double w[4];
  auto interp = [&](const std::vector<double>& y) {
    return std::exp(w[0] * y[i0] + w[1] * y[i0 + 1] + w[2] * y[i0 + 2] + w[3] * y[i0 + 3]);
  };
  AngularSpectra out;
  if (halo_.stencil(ln_ell, i0, w)) {
    out.hh = interp(halo_.a), out.hk = interp(halo_.b);
  } else {
    out = spectra_->halo_unit_bias(ell);
  }
  out.kk = kappa_.stencil(ln_ell, i0, w) ? interp(kappa_.a) : spectra_->kappa_kappa(ell);
  return out;
}

}  // namespace anacal::cov
