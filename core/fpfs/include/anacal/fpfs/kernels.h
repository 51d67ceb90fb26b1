#pragma once
// The FPFS basis kernels in Fourier space (docs/design/fpfs.md §4): 12 shapelet kernels (polar shapelets
// chi_nm of the Gaussian of width sigma_h, Re/Im parts) and 12 peak-detection kernels (v_i and their
// two shear derivatives), on the N x (N/2 + 1) half plane with k in rad/pixel, truncated where
// |k|^2 > kmax^2 and divided by N^2 so that a weighted half-plane sum is an inverse DFT.
#include <vector>

#include "anacal/fpfs/psf_fourier.h"
#include "anacal/fpfs/types.h"

namespace anacal::fpfs {

struct KernelBank {
  int npix = 0;
  double pixel_scale = 0;   // arcsec/pixel
  double sigma_arcsec = 0;  // sigma_h
  Kmax kmax;
  std::vector<HalfPlane> kernels;  // 12 (shapelets only) or 24, in Mode order
  int num_modes() const { return static_cast<int>(kernels.size()); }
};

// `detection_modes` adds the 12 peak-detection kernels after the shapelets.
KernelBank make_kernels(int npix, double pixel_scale, double sigma_arcsec, const Kmax& kmax, bool detection_modes);

}  // namespace anacal::fpfs
