#pragma once
// Shared vocabulary of the FPFS estimator: half-plane Fourier arrays, positions and the 24 linear
// modes (12 shapelet modes + 12 peak-detection modes) in AnaCal 0.7.1's order.
#include <array>
#include <complex>
#include <cstddef>
#include <string_view>
#include <vector>

namespace anacal::fpfs {

using Complex = std::complex<double>;

// A real-to-complex transform of an ny x nx real array: ny rows (ky index j <-> j for j <= ny/2,
// j - ny otherwise) of nx/2 + 1 columns (kx index i = 0..nx/2), row-major, FFTW's r2c layout.
struct HalfPlane {
  int ny = 0;
  int nx = 0;
  std::vector<Complex> values;

  HalfPlane() = default;
  HalfPlane(int ny_, int nx_) : ny(ny_), nx(nx_), values(static_cast<std::size_t>(ny_) * (nx_ / 2 + 1)) {}
  int nkx() const noexcept { return nx / 2 + 1; }
  Complex& operator()(int j, int i) { return values[static_cast<std::size_t>(j) * nkx() + i]; }
  const Complex& operator()(int j, int i) const { return values[static_cast<std::size_t>(j) * nkx() + i]; }
};

// A source position in pixels: y = row, x = column, 0-based, pixel centres on integers. Detections
// are integer pixels; forced positions may be fractional (AnaCal's Position{y, x}).
struct Position {
  double y = 0;
  double x = 0;
  friend bool operator==(const Position&, const Position&) = default;
};

// Indices of the linear modes.
enum Mode : int {
  kM00, kM20, kM22c, kM22s, kM40, kM42c, kM42s, kM44c, kM44s, kM60, kM64c, kM64s,
  kV0, kV1, kV2, kV3,                   // v_i = S(centre) - S(neighbour i), i = +x, +y, -x, -y
  kDV0Dg1, kDV1Dg1, kDV2Dg1, kDV3Dg1,   // dv_i/dg1
  kDV0Dg2, kDV1Dg2, kDV2Dg2, kDV3Dg2,   // dv_i/dg2
};
inline constexpr int kNumShapeletModes = 12;
inline constexpr int kNumModes = 24;

// Mode values of one source (flux/arcsec^2). Shape-only kernels fill the first 12.
using Modes = std::array<double, kNumModes>;

// "m00", "m20", ..., "v0", ..., "dv0_dg1", ..., "dv3_dg2".
std::string_view mode_name(int mode);

}  // namespace anacal::fpfs
