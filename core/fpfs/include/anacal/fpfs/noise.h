#pragma once
// Noise covariance of the linear modes (docs/design/fpfs.md §5, fpfs-anacal-notes.md §5):
//   Cov(M_a, M_b) = s^-4 sum_{half plane, |k| <= k_lim} w_k npf(k) / |P(k)|^2 Re[K_a(k) K_b*(k)],
// w_k = 1 on the kx = 0 and kx = N/2 columns, 2 elsewhere; the floor on |P|^2 is 1e-5 |P(0)|^2
// (AnaCal deconvolves the noise power by |P|^2 with its usual 1e-5 rule).
// AnaCal's process_image uses twice the image variance here whether or not it renoises; callers pass
// that doubled variance.
#include <array>
#include <vector>

#include "anacal/fpfs/kernels.h"

namespace anacal::fpfs {

// Row-major num_modes x num_modes matrix.
struct ModeCovariance {
  int num_modes = 0;
  std::vector<double> values;
  double operator()(int a, int b) const { return values[static_cast<std::size_t>(a) * num_modes + b]; }
};

// `variance` is the per-pixel variance the noise stands for (AnaCal: 2V). `noise_power`, if given,
// is the noise power spectrum on the kernels' N x (N/2 + 1) half plane (FFT order, k = 0 at (0, 0),
// real parts used); it is rescaled so that its k = 0 value is variance * N^2, i.e. it only sets the
// shape of the spectrum. Without it the noise is white (npf = variance * N^2).
// kInvalidArgument for a non-positive or non-finite variance, a spectrum of the wrong shape, or a
// spectrum whose k = 0 value is not positive and finite.
ModeCovariance mode_covariance(const KernelBank& kernels, const HalfPlane& psf_power, double variance,
                               const HalfPlane* noise_power = nullptr);

struct NoiseSigmas {
  double sigma0 = 0;                  // sqrt Cov(m00, m00)
  double sigma_v = 0;                 // mean of sqrt Cov(v_i, v_i)
  std::array<double, 4> sigma_vi{};   // each sqrt Cov(v_i, v_i)
};

// Needs a 24-mode covariance (kernels with detection modes).
NoiseSigmas noise_sigmas(const ModeCovariance& covariance);

}  // namespace anacal::fpfs
