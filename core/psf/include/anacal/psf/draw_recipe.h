#pragma once
// GalSim 2.8.4's drawImage by FFT, the steps written once for psf::draw (a lone profile) and
// render::Renderer (galaxy (x) PSF). In pixel units, as GalSim works after converting the profile
// to image coordinates (k in rad/pixel):
//   1. scales: stepk and maxk of the profile, the centring shift (stepk -> pi/(pi/stepk + |d|),
//      GalSim's Transformation) and, for method 'auto', the unit pixel (Convolution's rules with
//      stepk pi, maxk 2/maxk_threshold): drawn_scales();
//   2. grid: N = good_fft_size(max(good image size, the stamp recentred on its integer centre)),
//      at least minimum_fft_size; when the k grid of that N does not reach maxk, a larger one is
//      filled and folded (aliasing): fft_grid();
//   3. the k image F(k) (x pixel sinc) x e^{-i k.shift}, filled by the caller row by row, added
//      onto the stored half plane kx = 0..N/2 modulo N with its Hermitian partners: fold_k_row();
//   4. inverse FFT (the caller's engine), then the stamp read off the periodic grid around the
//      integer centre and divided by N^2: copy_wrapped_row().
#include <string_view>

#include "anacal/psf/profile.h"

namespace anacal::psf {

// sin(pi u)/(pi u), with GalSim's series below 1e-4: the unit pixel's FT at k = 2 pi u.
double pixel_sinc(double u);

// a mod n in [0, n).
inline int wrap_index(long long a, int n) {
  const long long r = a % n;
  return static_cast<int>(r < 0 ? r + n : r);
}

// GalSim's convolution rule for stepk: (stepk_a^-2 + stepk_b^-2)^-1/2.
double convolved_stepk(double stepk_a, double stepk_b);

struct DrawnScales {
  double stepk = 0;          // of the unshifted profile (x pixel), rad/pixel
  double shifted_stepk = 0;  // the same after the centring shift (what sizes the FFT)
  double maxk = 0;           // of what is transformed, rad/pixel
};

// Step 1 for a profile with stepk, maxk (rad/pixel) drawn `shift` pixels off the integer centre.
DrawnScales drawn_scales(double stepk, double maxk, double shift, bool with_pixel, const GSParams& gsparams);

// The smallest grid that holds an nx x ny stamp recentred on its integer centre (ix, iy).
long long recentred_size(int nx, int ny, int ix, int iy);

struct FftGrid {
  int n = 0;   // N of the N x N real-space grid
  int nk = 0;  // k grid before folding (== n unless maxk > Nyquist)
};

// Step 2 from the size the stamp needs (the larger of the good image size and recentred_size()).
// `fold` false keeps nk = n (a PSF image has no power beyond Nyquist). kResourceExhausted when a
// grid exceeds gsparams.maximum_fft_size: "<who>: FFT size <N> exceeds gsparams.maximum_fft_size
// = <max> for <profile> on a <nx>x<ny> stamp<hint>".
FftGrid fft_grid(long long min_size, double maxk, bool fold, const GSParams& gsparams, std::string_view who,
                 const Profile& profile, int nx, int ny, std::string_view hint = {});

// Step 3: adds row py of the k image (re[px], im[px] for px = 0..half_nk) onto the half plane
// `half` (n rows of n/2 + 1 interleaved re, im), k modulo n, with F(-k) = conj F(k) for px > 0.
// Rows must come in ascending py: the order of the additions is part of the result's bits.
void fold_k_row(int py, int half_nk, const double* re, const double* im, double* half, int n);

// Step 4: dst[i] (=|+=) grid_row[(i - ix) mod n] * norm for i = 0..nx-1. Inline: it is the
// renderer's per-row inner loop.
inline void copy_wrapped_row(const double* grid_row, int n, int ix, int nx, double norm, double* dst, bool add) {
  int col = wrap_index(-ix, n);
  for (int i = 0; i < nx; ++i) {
    const double v = grid_row[col] * norm;
    dst[i] = add ? dst[i] + v : v;
    if (++col == n) col = 0;
  }
}

}  // namespace anacal::psf
