#pragma once
// The PSF in Fourier space: its DFT on the stamp and patch grids, the 90-degree rotation used for
// the renoising image, the Fourier cut-off k_lim ("kmax") and the deconvolution factors 1/P with
// AnaCal's floor (docs/design/fpfs.md §3, fpfs-anacal-notes.md §2-3).
#include "anacal/core/image.h"
#include "anacal/fpfs/types.h"

namespace anacal::fpfs {

// Below this fraction of P(0), 1/P is replaced by 1/(kMinDeconvRatio P(0)).
inline constexpr double kMinDeconvRatio = 1e-5;
// P(0) must be real to this tolerance (a PSF centred on a pixel has a real k = 0 value anyway).
inline constexpr double kMaxImagP0 = 1e-10;

// DFT of the N x N PSF image as stored (centre at index (N/2, N/2), no shift): its phase cancels
// the phase of a stamp whose source sits at the same index.
HalfPlane psf_transform(const core::ImageD& psf);

// DFT of the PSF placed on an ny x nx grid with its centre pixel (N/2, N/2) at index (0, 0),
// wrapped periodically, so that deconvolving a patch keeps its image coordinates. ny, nx >= N.
HalfPlane psf_transform_at_origin(const core::ImageD& psf, int ny, int nx);

// F_rot(kx, ky) = F(ky, -kx) on a square grid (AnaCal's rotate90_f): in real space a point (x, y)
// moves to (-y, x) about index 0, and equally about index N/2, so a centred PSF stays centred.
HalfPlane rotate90(const HalfPlane& f);

// |F|^2 as a (real-valued) half plane.
HalfPlane power_spectrum(const HalfPlane& f);

struct Kmax {
  int steps = 0;           // k_lim in grid steps 2 pi / N, after rounding and clipping
  double raw_steps = 0;    // the first crossing in steps before rounding (0 if none)
  bool crossed = false;    // false: G^2/|P|^2 never fell below the threshold (steps = N/2 - 1)
  double kmax = 0;         // steps * 2 pi / N, rad/pixel
  double klim = 0;         // kmax / pixel_scale, rad/arcsec
};

// The smallest |k| <= pi (rad/pixel) on the N x N grid of `psf_power` (= |P|^2) where
// exp(-k^2 sigma_h^2 / s^2) / |P(k)|^2 < threshold, rounded (std::round) to whole steps and clipped
// to [N/5, N/2 - 1] (integer divisions), as AnaCal's get_kmax does.
Kmax find_kmax(const HalfPlane& psf_power, double pixel_scale, double sigma_arcsec, double threshold);

// The factor that deconvolves an array of the same grid: 0 where |k| > klim (k in rad/arcsec,
// k = 2 pi index / n / pixel_scale), 1/(1e-5 P(0)) where |P| < 1e-5 P(0), else 1/P.
// kInvalidArgument if |Im P(0)| > 1e-10 or P(0) <= 0.
HalfPlane deconvolution_factors(const HalfPlane& p, double pixel_scale, double klim);

}  // namespace anacal::fpfs
