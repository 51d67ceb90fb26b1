#include "anacal/analysis/profile.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/random.h"

namespace anacal::analysis {
namespace {

using core::ErrorCode;

std::string bin_name(const RadialBins& bins, std::size_t b) {
  std::ostringstream s;
  s.precision(8);
  s << "bin " << b << " [" << bins.lo(b) << ", " << bins.hi(b) << ") arcsec";
  return s.str();
}

struct Ratios {
  std::vector<double> t, x;
};

// Per-bin g_T and g_X of summed doubles; `what` names the resample in errors. Bins with no
// sources in the stack (`empty`) are NaN in every resample.
Ratios ratios(const RadialBins& bins, const std::vector<double>& et, const std::vector<double>& ex,
              const std::vector<double>& rt, const std::vector<double>& rx, const std::string& what,
              const std::vector<bool>& empty) {
  Ratios r;
  for (std::size_t b = 0; b < et.size(); ++b) {
    if (empty[b]) {
      r.t.push_back(std::nan(""));
      r.x.push_back(std::nan(""));
      continue;
    }
    if (!(rt[b] > 0))
      core::fail(ErrorCode::kFailedPrecondition, bin_name(bins, b) + ": sum of R_T is " + std::to_string(rt[b]) + " in " +
                                                     what + "; widen the bins or drop it");
    r.t.push_back(et[b] / rt[b]);
    r.x.push_back(rx[b] > 0 ? ex[b] / rx[b] : std::nan(""));
  }
  return r;
}

void accumulate_cov(std::vector<double>& cov, const std::vector<double>& d, double scale) {
  const std::size_t n = d.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) cov[i * n + j] += scale * d[i] * d[j];
}

}  // namespace

ErrorOptions ErrorOptions::parse(std::string_view text, std::uint64_t seed) {
  ErrorOptions o;
  o.seed = seed;
  if (text == "none") {
    o.method = ErrorMethod::kNone;
  } else if (text == "shape") {
    o.method = ErrorMethod::kShapeNoise;
  } else if (text == "jackknife") {
    o.method = ErrorMethod::kJackknife;
  } else if (text.substr(0, 10) == "bootstrap:") {
    o.method = ErrorMethod::kBootstrap;
    const std::string_view n = text.substr(10);
    int v = 0;
    const auto [p, ec] = std::from_chars(n.data(), n.data() + n.size(), v);
    if (ec != std::errc() || p != n.data() + n.size() || v < 2 || v > 10000000)
      core::fail(ErrorCode::kInvalidArgument, "errors '" + std::string(text) + "': N must be an integer in [2, 1e7]");
    o.bootstrap_samples = v;
  } else {
    core::fail(ErrorCode::kInvalidArgument,
               "errors '" + std::string(text) + "': expected none, shape, jackknife or bootstrap:N");
  }
  return o;
}

std::string to_string(ErrorMethod m) {
  switch (m) {
    case ErrorMethod::kNone: return "none";
    case ErrorMethod::kShapeNoise: return "shape";
    case ErrorMethod::kJackknife: return "jackknife";
    case ErrorMethod::kBootstrap: return "bootstrap";
  }
  return "?";
}

ProfileSums total(const std::vector<ProfileSums>& parts) {
  if (parts.empty()) core::fail(ErrorCode::kInvalidArgument, "profile: no catalogues");
  ProfileSums t = parts.front();
  for (std::size_t k = 1; k < parts.size(); ++k) t += parts[k];
  return t;
}

Profile estimate_profile(const std::vector<ProfileSums>& parts, const ErrorOptions& errors) {
  const ProfileSums all = total(parts);
  const RadialBins& bins = all.bins();
  const std::size_t nb = bins.size(), K = parts.size();
  Profile p;
  p.error_method = errors.method;
  p.num_catalogues = static_cast<int>(K);
  std::int64_t n_all = 0;
  double r_all = 0;
  std::vector<bool> empty(nb, false);
  for (std::size_t b = 0; b < nb; ++b) {
    const BinSums& s = all.bin(b);
    if (s.count == 0) {  // a row of NaN with n = 0; the caller warns
      empty[b] = true;
      p.empty_bins.push_back(b);
      continue;
    }
    n_all += s.count;
    r_all += s.r_t.value();
  }
  if (p.empty_bins.size() == nb)
    core::fail(ErrorCode::kFailedPrecondition, "no bin has sources (" + std::to_string(nb) +
                                                   " bins from " + bin_name(bins, 0) + "); check the centre and the bins");
  p.global_r_t = r_all / static_cast<double>(n_all);
  std::vector<double> et(nb), ex(nb), rt(nb), rx(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const BinSums& s = all.bin(b);
    et[b] = s.e_t.value(), ex[b] = s.e_x.value(), rt[b] = s.r_t.value(), rx[b] = s.r_x.value();
  }
  const Ratios g = ratios(bins, et, ex, rt, rx, "the stack", empty);
  for (std::size_t b = 0; b < nb; ++b) {
    const BinSums& s = all.bin(b);
    ProfileBin out;
    out.theta_lo = bins.lo(b);
    out.theta_hi = bins.hi(b);
    if (empty[b]) {
      const double nan = std::nan("");
      out.theta_mean = out.g_t = out.g_x = out.g_t_global = out.g_x_global = out.r_t = out.r_x = nan;
      out.g_t_err = out.g_x_err = nan;
      p.bins.push_back(out);  // sum_r_t = sum_w = 0, n_sources = 0
      continue;
    }
    out.theta_mean = s.r_t_theta.value() / rt[b];
    out.g_t = g.t[b];
    out.g_x = g.x[b];
    const double n = static_cast<double>(s.count);
    out.g_t_global = et[b] / n / p.global_r_t;
    out.g_x_global = ex[b] / n / p.global_r_t;
    out.r_t = rt[b] / n;
    out.r_x = rx[b] / n;
    out.sum_r_t = rt[b];
    out.sum_w = s.w.value();
    out.n_sources = s.count;
    p.bins.push_back(out);
  }

  p.cov_t.assign(nb * nb, 0.0);
  p.cov_x.assign(nb * nb, 0.0);
  if (errors.method == ErrorMethod::kShapeNoise) {
    for (std::size_t b = 0; b < nb; ++b) {
      p.cov_t[b * nb + b] = all.bin(b).e_t2.value() / (rt[b] * rt[b]);
      p.cov_x[b * nb + b] = all.bin(b).e_x2.value() / (rx[b] * rx[b]);
    }
  } else if (errors.method == ErrorMethod::kJackknife || errors.method == ErrorMethod::kBootstrap) {
    if (K < 2)
      core::fail(ErrorCode::kInvalidArgument, to_string(errors.method) + " errors need at least 2 catalogues (got " +
                                                  std::to_string(K) + "); use shape-noise errors for one");
    // Per-part sums as doubles (resampling needs no exactness; the jackknife subtracts exactly).
    std::vector<Ratios> samples;
    if (errors.method == ErrorMethod::kJackknife) {
      for (std::size_t k = 0; k < K; ++k) {
        const ProfileSums rest = all - parts[k];
        std::vector<double> a(nb), bx(nb), c(nb), d(nb);
        for (std::size_t b = 0; b < nb; ++b) {
          a[b] = rest.bin(b).e_t.value(), bx[b] = rest.bin(b).e_x.value();
          c[b] = rest.bin(b).r_t.value(), d[b] = rest.bin(b).r_x.value();
        }
        samples.push_back(ratios(bins, a, bx, c, d, "the jackknife sample without catalogue " + std::to_string(k), empty));
      }
    } else {
      std::vector<std::vector<double>> pet(K, std::vector<double>(nb)), pex = pet, prt = pet, prx = pet;
      for (std::size_t k = 0; k < K; ++k)
        for (std::size_t b = 0; b < nb; ++b) {
          const BinSums& s = parts[k].bin(b);
          pet[k][b] = s.e_t.value(), pex[k][b] = s.e_x.value(), prt[k][b] = s.r_t.value(), prx[k][b] = s.r_x.value();
        }
      core::Rng rng(errors.seed, 0x70726f66ULL);  // "prof"
      for (int r = 0; r < errors.bootstrap_samples; ++r) {
        std::vector<double> a(nb, 0.0), bx(nb, 0.0), c(nb, 0.0), d(nb, 0.0);
        for (std::size_t i = 0; i < K; ++i) {
          const auto k = std::min<std::size_t>(K - 1, static_cast<std::size_t>(rng.uniform() * static_cast<double>(K)));
          for (std::size_t b = 0; b < nb; ++b) a[b] += pet[k][b], bx[b] += pex[k][b], c[b] += prt[k][b], d[b] += prx[k][b];
        }
        samples.push_back(ratios(bins, a, bx, c, d, "bootstrap sample " + std::to_string(r), empty));
      }
      p.bootstrap_samples = errors.bootstrap_samples;
      p.seed = errors.seed;
    }
    const double m = static_cast<double>(samples.size());
    std::vector<double> mean_t(nb, 0.0), mean_x(nb, 0.0);
    for (const Ratios& s : samples)
      for (std::size_t b = 0; b < nb; ++b) mean_t[b] += s.t[b] / m, mean_x[b] += s.x[b] / m;
    const double scale = errors.method == ErrorMethod::kJackknife ? (m - 1.0) / m : 1.0 / (m - 1.0);
    for (const Ratios& s : samples) {
      std::vector<double> dt(nb), dx(nb);
      for (std::size_t b = 0; b < nb; ++b) dt[b] = s.t[b] - mean_t[b], dx[b] = s.x[b] - mean_x[b];
      accumulate_cov(p.cov_t, dt, scale);
      accumulate_cov(p.cov_x, dx, scale);
    }
  }
  for (std::size_t b = 0; b < nb; ++b) {
    p.bins[b].g_t_err = std::sqrt(p.cov_t[b * nb + b]);
    p.bins[b].g_x_err = std::sqrt(p.cov_x[b * nb + b]);
  }
  return p;
}

}  // namespace anacal::analysis
