#pragma once
// Rendering a profile into a pixel stamp exactly as GalSim 2.8.4's drawImage does.
#include "anacal/core/image.h"
#include "anacal/psf/profile.h"

namespace anacal::psf {

enum class DrawMethod {
  kAuto,     // GalSim 'auto': convolve with the square pixel, render by FFT
  kNoPixel,  // GalSim 'no_pixel': analytic-x profiles sampled in real space at pixel centres
             // times the pixel area; otherwise FFT without the pixel
};

// Where the profile centre lands, before the offset.
enum class StampCentre {
  kIndex,      // pixel index (N/2, N/2): AnaCal's PSF convention, what the measurement expects
  kGeometric,  // ((N-1)/2, (N-1)/2): GalSim's true centre, as in the reference stamps
};

struct DrawOptions {
  int nx = 64;
  int ny = 64;
  double pixel_scale = 0.2;  // arcsec / pixel
  DrawMethod method = DrawMethod::kAuto;
  StampCentre centre = StampCentre::kIndex;
  double offset_x = 0.0;  // pixels, added to the centre
  double offset_y = 0.0;
};

// Sizes and the FFT grid GalSim would use (exposed for tests and logs).
struct FftLayout {
  int good_image_size = 0;  // GalSim's automatic stamp size for the (pixel-convolved, unshifted)
                            // profile; 42 for Moffat(2.5, 0.8") at 0.2"
  int fft_size = 0;         // N of the N x N real-space FFT grid (0: drawn in real space). The
                            // centring shift enlarges the radius GalSim sizes it from.
  int k_size = 0;           // k grid before folding (== fft_size unless maxk > Nyquist)
};

// GalSim's good_fft_size: the smallest 2^n or 3*2^n >= n.
int good_fft_size(int n);
// GalSim's automatic stamp size: even ceil(2 pi / (pixel_scale * stepk)).
int good_image_size(double stepk, double pixel_scale);

FftLayout fft_layout(const Profile& profile, const DrawOptions& options);

// kInvalidArgument for bad sizes or scale; kResourceExhausted when the FFT would exceed
// gsparams.maximum_fft_size.
core::ImageD draw(const Profile& profile, const DrawOptions& options);

}  // namespace anacal::psf
