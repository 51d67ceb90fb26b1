#pragma once
// Effective settings of the estimator and of the observation. Plain structs; building them from
// YAML and --set overrides (with validation) is in config_builder.h.
#include <optional>
#include <string>
#include <vector>

namespace anacal::config {

// How c0, omega_r2, v_min and omega_v are given.
enum class ThresholdUnits {
  kAbsolute,  // flux units referenced to zero point 30, multiplied by 10^((mag_zero-30)/2.5) (AnaCal 0.7.1)
  kSigma,     // multiples of the measured mode noise: c0, omega_r2 in sigma0; v_min, omega_v in sigma_v
};

// FPFS estimator settings; names follow AnaCal 0.7.1's FpfsConfig (docs/design/fpfs.md §10).
struct FpfsSettings {
  std::string preset = "anacal071";
  int npix = 64;
  double kmax_thres = 1e-12;
  int bound = 35;
  double sigma_shapelets = 0.52;   // arcsec
  double sigma_shapelets1 = -1.0;  // extra kernel (<= 0: off)
  double sigma_shapelets2 = -1.0;
  double pthres = 0.12;
  double fthres = 8.0;
  double omega_r2 = 4.8;
  double r2_min = 0.1;
  double omega_v = 0.9;
  double v_min = 0.45;
  double snr_min = 12.0;
  double c0 = 8.4;
  std::optional<double> m00_max = 500.0;  // upper M00 cut, not rescaled by mag_zero; nullopt = off
  ThresholdUnits threshold_units = ThresholdUnits::kAbsolute;
};

struct PsfSettings {
  std::string model = "moffat";  // moffat | gaussian | image
  double fwhm = 0.8;             // arcsec (moffat, gaussian)
  double beta = 2.5;             // moffat
  std::string file;              // model = image: FITS file
  std::string hdu;               // model = image: HDU index or EXTNAME (empty = first image)
};

struct ObservationSettings {
  std::optional<double> pixel_scale;     // arcsec/pixel; nullopt = from the image header
  double mag_zero = 30.0;
  std::optional<double> noise_variance;  // per pixel; nullopt = from the header or estimated
  PsfSettings psf;
};

struct Settings {
  FpfsSettings fpfs;
  ObservationSettings observation;
};

// Names of the built-in estimator presets: "anacal071" (default) and "paper_table1".
std::vector<std::string> preset_names();
// kInvalidArgument naming the preset and listing the known ones.
FpfsSettings fpfs_preset(const std::string& name);

// 10^((mag_zero - 30)/2.5): the factor AnaCal 0.7.1 applies to the absolute thresholds.
double zero_point_ratio(double mag_zero);

}  // namespace anacal::config
