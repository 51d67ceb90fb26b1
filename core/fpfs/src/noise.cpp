#include "anacal/fpfs/noise.h"

#include <cmath>
#include <sstream>

#include "anacal/core/error.h"

namespace anacal::fpfs {

ModeCovariance mode_covariance(const KernelBank& kernels, const HalfPlane& psf_power, double variance,
                               const HalfPlane* noise_power) {
  const int n = kernels.npix;
  if (!(variance > 0) || !std::isfinite(variance)) {
    std::ostringstream msg;
    msg << "noise variance must be positive and finite, got " << variance;
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  const double white = variance * n * n;
  double scale = 0;
  if (noise_power) {
    if (noise_power->ny != n || noise_power->nx != n) {
      core::fail(core::ErrorCode::kInvalidArgument,
                 "noise power spectrum must be given on the " + std::to_string(n) + " x " + std::to_string(n / 2 + 1) +
                     " half plane of the stamp, got " + std::to_string(noise_power->ny) + " x " +
                     std::to_string(noise_power->nkx()));
    }
    const double p0 = (*noise_power)(0, 0).real();
    if (!(p0 > 0) || !std::isfinite(p0))
      core::fail(core::ErrorCode::kInvalidArgument, "noise power spectrum must be positive and finite at k = 0");
    scale = white / p0;
  }
  // npf / |P|^2 with the deconvolution rule (cut at k_lim, floor), times the half-plane weight.
  const HalfPlane inv_power = deconvolution_factors(psf_power, kernels.pixel_scale, kernels.kmax.klim);
  std::vector<double> weight(inv_power.values.size(), 0.0);
  std::vector<int> points;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < inv_power.nkx(); ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * inv_power.nkx() + i;
      const double npf = noise_power ? noise_power->values[k].real() * scale : white;
      const double w = (i == 0 || i == n / 2) ? 1.0 : 2.0;
      weight[k] = w * (npf * inv_power.values[k].real());
      if (weight[k] != 0) points.push_back(static_cast<int>(k));
    }
  const int m = kernels.num_modes();
  ModeCovariance cov;
  cov.num_modes = m;
  cov.values.assign(static_cast<std::size_t>(m) * m, 0.0);
  const double s2 = kernels.pixel_scale * kernels.pixel_scale;
  const double s4 = s2 * s2;
  for (int a = 0; a < m; ++a)
    for (int b = a; b < m; ++b) {
      double sum = 0;
      for (int k : points) {
        const Complex ka = kernels.kernels[a].values[k], kb = kernels.kernels[b].values[k];
        sum += weight[k] * (ka.real() * kb.real() + ka.imag() * kb.imag());
      }
      cov.values[static_cast<std::size_t>(a) * m + b] = cov.values[static_cast<std::size_t>(b) * m + a] = sum / s4;
    }
  return cov;
}

NoiseSigmas noise_sigmas(const ModeCovariance& covariance) {
  if (covariance.num_modes < kNumModes)
    core::fail(core::ErrorCode::kInvalidArgument, "noise_sigmas needs the covariance of all 24 modes");
  NoiseSigmas out;
  out.sigma0 = std::sqrt(covariance(kM00, kM00));
  double sum = 0;
  for (int i = 0; i < 4; ++i) {
    out.sigma_vi[i] = std::sqrt(covariance(kV0 + i, kV0 + i));
    sum += out.sigma_vi[i];
  }
  out.sigma_v = sum / 4.0;
  return out;
}

}  // namespace anacal::fpfs
