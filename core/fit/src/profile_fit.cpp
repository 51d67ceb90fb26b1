#include "anacal/fit/profile_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>

#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/core/threads.h"
#include "anacal/fit/optimizer.h"

namespace anacal::fit {
namespace {

constexpr double kMinusInf = -std::numeric_limits<double>::infinity();

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

// χ² = |W r|² with W = L⁻¹ (C = L Lᵀ) restricted to the used bins, lower triangular; for σ only,
// W is diagonal. Precomputing W keeps Eigen out of the sampler's inner loop (n ≈ 15).
struct Whitener {
  int n = 0;
  std::vector<double> w;  // n × n row-major, lower triangle
  bool diagonal = true;

  double chi2(const double* r) const {
    double sum = 0;
    if (diagonal) {
      for (int i = 0; i < n; ++i) sum += (w[i * n + i] * r[i]) * (w[i * n + i] * r[i]);
      return sum;
    }
    for (int i = 0; i < n; ++i) {
      double s = 0;
      const double* row = w.data() + i * n;
      for (int j = 0; j <= i; ++j) s += row[j] * r[j];
      sum += s * s;
    }
    return sum;
  }
};

Whitener make_whitener(const ProfileData& d, const std::vector<int>& used) {
  Whitener wh;
  const int n = static_cast<int>(used.size());
  const int nall = static_cast<int>(d.g_t.size());
  wh.n = n;
  wh.w.assign(static_cast<std::size_t>(n) * n, 0.0);
  if (d.covariance.empty()) {
    for (int i = 0; i < n; ++i) wh.w[i * n + i] = 1.0 / d.sigma[used[i]];
    return wh;
  }
  wh.diagonal = false;
  Eigen::MatrixXd c(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c(i, j) = d.covariance[static_cast<std::size_t>(used[i]) * nall + used[j]];
  Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success)
    invalid(d.source + ": the covariance of the bins used is not positive-definite");
  const Eigen::MatrixXd l_inv = llt.matrixL().solve(Eigen::MatrixXd::Identity(n, n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) wh.w[i * n + j] = l_inv(i, j);
  return wh;
}

// Percentile as numpy.percentile's default (linear interpolation between order statistics).
double percentile(std::vector<double>& sorted, double q) {
  const double pos = q / 100.0 * static_cast<double>(sorted.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (pos - static_cast<double>(i)) * (sorted[i + 1] - sorted[i]);
}

void summarise(ParameterSummary& p, std::vector<double> values) {
  double mean = 0, var = 0;
  for (double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  for (double v : values) var += (v - mean) * (v - mean);
  p.mean = mean;
  p.stddev = values.size() > 1 ? std::sqrt(var / static_cast<double>(values.size() - 1)) : 0.0;
  std::sort(values.begin(), values.end());
  p.p16 = percentile(values, 16);
  p.median = percentile(values, 50);
  p.p84 = percentile(values, 84);
}

}  // namespace

std::string to_string(ConcentrationMode mode) {
  switch (mode) {
    case ConcentrationMode::kFree: return "free";
    case ConcentrationMode::kFixed: return "fixed";
    case ConcentrationMode::kRelation: return "relation";
  }
  return "?";
}

void validate_profile(const ProfileData& d) {
  const std::string& s = d.source;
  const std::size_t n = d.g_t.size();
  if (n == 0) invalid(s + ": the profile has no bins");
  if (d.theta_lo.size() != n || d.theta_hi.size() != n)
    invalid(s + ": theta_lo, theta_hi and g_t differ in length (" + std::to_string(d.theta_lo.size()) + ", " +
            std::to_string(d.theta_hi.size()) + ", " + std::to_string(n) + ")");
  for (std::size_t b = 0; b < n; ++b) {
    if (!(std::isfinite(d.theta_lo[b]) && std::isfinite(d.theta_hi[b]) && d.theta_lo[b] >= 0 &&
          d.theta_lo[b] < d.theta_hi[b]))
      invalid(s + ": bin " + std::to_string(b) + " needs finite 0 <= theta_lo < theta_hi (got " + core::format_significant(d.theta_lo[b], 10) +
              ", " + core::format_significant(d.theta_hi[b], 10) + ")");
    if (!std::isfinite(d.g_t[b])) invalid(s + ": g_t of bin " + std::to_string(b) + " is not finite");
  }
  if (d.covariance.empty()) {
    if (d.sigma.empty()) invalid(s + ": needs per-bin sigma (g_t_err) or a covariance");
    if (d.sigma.size() != n)
      invalid(s + ": sigma has " + std::to_string(d.sigma.size()) + " values for " + std::to_string(n) + " bins");
    for (std::size_t b = 0; b < n; ++b)
      if (!(std::isfinite(d.sigma[b]) && d.sigma[b] > 0))
        invalid(s + ": sigma of bin " + std::to_string(b) + " must be finite and > 0 (got " + core::format_significant(d.sigma[b], 10) + ")");
    return;
  }
  if (d.covariance.size() != n * n)
    invalid(s + ": the covariance has " + std::to_string(d.covariance.size()) + " entries, expected " +
            std::to_string(n) + " x " + std::to_string(n) + " for " + std::to_string(n) + " bins");
  validate_covariance(d.covariance, s);
}

void validate_covariance(const std::vector<double>& covariance, const std::string& s) {
  const auto n = static_cast<std::size_t>(std::llround(std::sqrt(static_cast<double>(covariance.size()))));
  if (n == 0 || n * n != covariance.size())
    invalid(s + ": the covariance has " + std::to_string(covariance.size()) + " entries, not N x N");
  double scale = 0;
  for (std::size_t i = 0; i < n * n; ++i) {
    if (!std::isfinite(covariance[i]))
      invalid(s + ": covariance entry (" + std::to_string(i / n) + ", " + std::to_string(i % n) + ") is not finite");
    scale = std::max(scale, std::abs(covariance[i]));
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (std::abs(covariance[i * n + j] - covariance[j * n + i]) > 1e-8 * scale)
        invalid(s + ": the covariance is not symmetric at (" + std::to_string(i) + ", " + std::to_string(j) + ")");
  Eigen::MatrixXd c(n, n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) c(i, j) = covariance[i * n + j];
  Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success) invalid(s + ": the covariance is not positive-definite");
}

double scale_cut_arcsec(const ProfileFitOptions& o) {
  if (o.rmin_arcsec > 0 && o.rmin_mpc > 0) invalid("fit: give the scale cut in arcsec or in Mpc, not both");
  if (!(o.rmin_arcsec >= 0) || !(o.rmin_mpc >= 0)) invalid("fit: the scale cut must be >= 0");
  if (o.rmin_mpc <= 0) return o.rmin_arcsec;
  if (!(o.arcsec_per_mpc > 0)) invalid("fit: a scale cut in Mpc needs arcsec_per_mpc (the lens distance)");
  return o.rmin_mpc * o.arcsec_per_mpc;
}

std::vector<int> bins_after_scale_cut(const ProfileData& d, double rmin_arcsec) {
  std::vector<int> used;
  for (std::size_t b = 0; b < d.g_t.size(); ++b)
    if (d.theta_lo[b] >= rmin_arcsec * (1 - 1e-12)) used.push_back(static_cast<int>(b));
  return used;
}

FitSummary fit_profile(const ProfileData& data, const BinnedModel& model, const ProfileFitOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  validate_profile(data);
  const std::size_t nbins = data.g_t.size();
  if (model.bins() != nbins)
    invalid(data.source + ": the model predicts " + std::to_string(model.bins()) + " bins, the profile has " +
            std::to_string(nbins));
  if (!(o.log10_mass_min < o.log10_mass_max) || !(o.concentration_min < o.concentration_max) ||
      !std::isfinite(o.log10_mass_min) || !std::isfinite(o.log10_mass_max) || !std::isfinite(o.concentration_min) ||
      !std::isfinite(o.concentration_max))
    invalid("fit: the prior ranges must be finite with min < max");
  if (o.mode == ConcentrationMode::kFixed && !(std::isfinite(o.fixed_concentration) && o.fixed_concentration > 0))
    invalid("fit: the fixed concentration must be finite and > 0 (got " + core::format_significant(o.fixed_concentration, 10) + ")");
  const double cut = scale_cut_arcsec(o);

  FitSummary s;
  s.mode = o.mode;
  s.scale_cut_arcsec = cut;
  s.bins_used = bins_after_scale_cut(data, cut);
  const int nfree = o.mode == ConcentrationMode::kFree ? 2 : 1;
  if (static_cast<int>(s.bins_used.size()) < nfree + 1)
    invalid(data.source + ": the scale cut at " + core::format_significant(cut, 10) + " arcsec leaves " + std::to_string(s.bins_used.size()) +
            " bins, fewer than the " + std::to_string(nfree + 1) + " needed");
  const Whitener wh = make_whitener(data, s.bins_used);
  if (o.mode == ConcentrationMode::kRelation && !(o.relation && o.relation->c_of_m))
    invalid("fit: concentration mode 'relation' needs a c(M) relation");
  const ConcentrationRelation relation = o.relation ? *o.relation : ConcentrationRelation{};
  switch (o.mode) {
    case ConcentrationMode::kFree: s.concentration_model = "free"; break;
    case ConcentrationMode::kFixed: s.concentration_model = "fixed:" + core::format_significant(o.fixed_concentration, 10); break;
    case ConcentrationMode::kRelation: s.concentration_model = relation.name; break;
  }

  auto concentration_of = [&](std::span<const double> x) {
    switch (o.mode) {
      case ConcentrationMode::kFree: return x[1];
      case ConcentrationMode::kFixed: return o.fixed_concentration;
      case ConcentrationMode::kRelation: break;
    }
    return relation.c_of_m(std::pow(10.0, x[0]));
  };
  // χ² of a parameter vector; +inf for a model the data cannot describe.
  auto chi2_of = [&](std::span<const double> x) {
    thread_local std::vector<double> prediction, residual;
    prediction.resize(nbins);
    residual.resize(s.bins_used.size());
    const double c = concentration_of(x);
    if (!(std::isfinite(c) && c > 0)) return std::numeric_limits<double>::infinity();
    model.predict(x[0], c, prediction);
    for (std::size_t i = 0; i < s.bins_used.size(); ++i) {
      const int b = s.bins_used[i];
      residual[i] = prediction[b] - data.g_t[b];
    }
    const double chi2 = wh.chi2(residual.data());
    return std::isfinite(chi2) ? chi2 : std::numeric_limits<double>::infinity();
  };
  const LogProbability log_prob = [&](std::span<const double> x) {
    if (!(x[0] > o.log10_mass_min && x[0] < o.log10_mass_max)) return kMinusInf;
    if (nfree == 2 && !(x[1] > o.concentration_min && x[1] < o.concentration_max)) return kMinusInf;
    return -0.5 * chi2_of(x);
  };

  // Maximum posterior: the best point of a coarse grid over the prior, then Nelder–Mead. The grid
  // makes the start independent of any guess and keeps the local optimiser in the right basin.
  const auto t_opt = std::chrono::steady_clock::now();
  std::vector<double> start(nfree);
  double best_grid = kMinusInf;
  const int nm = 61, nc = nfree == 2 ? 29 : 1;
  std::vector<double> x(nfree);
  for (int i = 0; i < nm; ++i) {
    x[0] = o.log10_mass_min + (o.log10_mass_max - o.log10_mass_min) * (i + 0.5) / nm;
    for (int j = 0; j < nc; ++j) {
      if (nfree == 2) x[1] = o.concentration_min + (o.concentration_max - o.concentration_min) * (j + 0.5) / nc;
      const double lp = log_prob(x);
      if (lp > best_grid) {
        best_grid = lp;
        start = x;
      }
    }
  }
  if (!std::isfinite(best_grid)) invalid(data.source + ": the model gives no finite chi2 anywhere on the prior grid");
  std::vector<double> step{0.02};
  if (nfree == 2) step.push_back(0.2);
  OptimizerResult best = maximize_nelder_mead(log_prob, start, step);
  s.optimizer_evaluations = best.evaluations;
  s.optimizer_converged = best.converged;
  s.optimizer_seconds = core::seconds_since(t_opt);

  s.walkers = o.sampler.walkers;
  s.steps = o.sampler.steps;
  s.burn = o.sampler.burn;
  s.thin = o.sampler.thin;
  s.seed = o.sampler.seed;
  s.threads = core::resolve_threads(o.sampler.threads);
  s.log10_mass.name = "log10_mass";
  s.concentration.name = "concentration";
  s.concentration.free = nfree == 2;

  if (o.run_sampler) {
    const auto t_mc = std::chrono::steady_clock::now();
    const std::vector<double> widths(nfree, o.initial_ball_width);
    const std::vector<double> init = initial_ball(log_prob, best.x, widths, o.sampler.walkers, o.sampler.seed);
    s.chain = run_ensemble_sampler(log_prob, nfree, init, o.sampler);
    s.sampler_seconds = core::seconds_since(t_mc);
    const SamplerResult& r = s.chain;
    s.acceptance = r.acceptance;
    s.mean_acceptance = r.mean_acceptance();
    s.samples = static_cast<std::size_t>(r.kept_steps) * r.walkers;
    const std::vector<double> tau_kept = autocorrelation_time(r);
    double max_tau = 0;
    s.converged = true;
    for (double t : tau_kept) {
      s.autocorr_time.push_back(t * o.sampler.thin);
      max_tau = std::max(max_tau, t);
      if (!(r.kept_steps > o.converged_tau_factor * t)) s.converged = false;
    }
    s.effective_samples = max_tau > 0 ? static_cast<double>(s.samples) / max_tau : 0.0;

    std::vector<double> lm(s.samples), cc(s.samples);
    std::size_t best_sample = 0;
    for (std::size_t i = 0; i < s.samples; ++i) {
      lm[i] = r.chain[i * nfree];
      cc[i] = concentration_of(std::span<const double>(r.chain.data() + i * nfree, nfree));
      if (r.log_prob[i] > r.log_prob[best_sample]) best_sample = i;
    }
    summarise(s.log10_mass, lm);
    summarise(s.concentration, cc);
    if (nfree == 2 && s.log10_mass.stddev > 0 && s.concentration.stddev > 0) {
      double cov = 0;
      for (std::size_t i = 0; i < s.samples; ++i) cov += (lm[i] - s.log10_mass.mean) * (cc[i] - s.concentration.mean);
      s.correlation = cov / static_cast<double>(s.samples - 1) / (s.log10_mass.stddev * s.concentration.stddev);
    }
    // The best walker may beat the grid start if the posterior has several basins: polish it too.
    if (r.log_prob[best_sample] > best.log_prob + 1e-9) {
      const std::vector<double> xb(r.chain.begin() + best_sample * nfree, r.chain.begin() + (best_sample + 1) * nfree);
      OptimizerResult polished = maximize_nelder_mead(log_prob, xb, step);
      s.optimizer_evaluations += polished.evaluations;
      if (polished.log_prob > best.log_prob) best = polished;
    }
  }

  s.log10_mass.best_fit = best.x[0];
  s.concentration.best_fit = concentration_of(best.x);
  if (!o.run_sampler) {
    for (ParameterSummary* p : {&s.log10_mass, &s.concentration}) p->median = p->p16 = p->p84 = p->mean = p->best_fit;
  } else if (o.mode == ConcentrationMode::kFixed) {
    s.concentration.median = s.concentration.p16 = s.concentration.p84 = s.concentration.mean = o.fixed_concentration;
    s.concentration.stddev = 0;
  }
  s.chi2 = -2.0 * best.log_prob;
  s.dof = static_cast<int>(s.bins_used.size()) - nfree;
  s.chi2_per_dof = s.chi2 / s.dof;

  // usable: every check below passes; message names the first that failed.
  const double lm_span = o.log10_mass_max - o.log10_mass_min, c_span = o.concentration_max - o.concentration_min;
  const bool at_edge = std::min(best.x[0] - o.log10_mass_min, o.log10_mass_max - best.x[0]) < 1e-3 * lm_span ||
                       (nfree == 2 && std::min(best.x[1] - o.concentration_min, o.concentration_max - best.x[1]) <
                                          1e-3 * c_span);
  if (!std::isfinite(s.chi2)) s.message = "chi2 at the best fit is not finite";
  else if (at_edge) s.message = "the best fit lies at the edge of the prior";
  else if (!o.run_sampler) s.message = "optimiser only (no sampler run)";
  else if (!s.converged) s.message = "chain shorter than " + core::format_significant(o.converged_tau_factor, 10) + " autocorrelation times";
  else if (!(s.mean_acceptance >= o.min_acceptance && s.mean_acceptance <= o.max_acceptance))
    s.message = "mean acceptance " + core::format_significant(s.mean_acceptance, 10) + " outside [" + core::format_significant(o.min_acceptance, 10) + ", " +
                core::format_significant(o.max_acceptance, 10) + "]";
  else s.message = "ok";
  s.usable = s.message == "ok";
  s.total_seconds = core::seconds_since(t_start);
  return s;
}

std::string FitSummary::brief_report() const {
  std::ostringstream out;
  out << "NFW fit (" << concentration_model << "): " << (usable ? "usable" : "NOT usable") << " (" << message << ")\n";
  auto line = [&](const ParameterSummary& p) {
    out << "  " << p.name << ": best " << core::format_significant(p.best_fit, 10);
    if (samples > 0 && (p.free || mode == ConcentrationMode::kRelation))
      out << ", median " << core::format_significant(p.median, 10) << " +" << core::format_significant(p.p84 - p.median, 10) << " -" << core::format_significant(p.median - p.p16, 10);
    if (!p.free) out << (mode == ConcentrationMode::kFixed ? " (fixed)" : " (from c(M))");
    out << "\n";
  };
  line(log10_mass);
  line(concentration);
  out << "  chi2 " << core::format_significant(chi2, 10) << " for " << dof << " dof (chi2/dof " << core::format_significant(chi2_per_dof, 10) << "), "
      << bins_used.size() << " bins";
  if (scale_cut_arcsec > 0) out << " with theta_lo >= " << core::format_significant(scale_cut_arcsec, 10) << " arcsec";
  out << "\n";
  if (samples > 0) {
    out << "  sampler: " << walkers << " walkers x " << steps << " steps (burn " << burn << ", thin " << thin
        << ", seed " << seed << ", " << threads << " threads), " << samples << " samples, acceptance "
        << core::format_significant(mean_acceptance, 10) << ", tau";
    for (double t : autocorr_time) out << " " << core::format_significant(t, 10);
    out << " steps, " << (converged ? "converged" : "NOT converged") << ", N_eff " << core::format_significant(effective_samples, 10) << "\n";
  }
  out << "  time: optimiser " << core::format_significant(optimizer_seconds, 10) << " s (" << optimizer_evaluations << " evaluations), sampler "
      << core::format_significant(sampler_seconds, 10) << " s, total " << core::format_significant(total_seconds, 10) << " s\n";
  return out.str();
}

}  // namespace anacal::fit
