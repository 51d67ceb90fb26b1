#include "anacal/config/settings.h"

#include <cmath>

#include "anacal/core/error.h"

namespace anacal::config {

std::vector<std::string> preset_names() { return {"anacal071", "paper_table1"}; }

FpfsSettings fpfs_preset(const std::string& name) {
  FpfsSettings fpfs;  // the struct defaults are AnaCal 0.7.1's FpfsConfig
  if (name == "anacal071") return fpfs;
  if (name == "paper_table1") {
    // Li et al. 2024, Table 1 (docs/design/fpfs.md §10): the cut parameters as multiples of the measured noise.
    fpfs.preset = name;
    fpfs.threshold_units = ThresholdUnits::kSigma;
    fpfs.c0 = 4.0;        // x sigma0
    fpfs.omega_r2 = 1.6;  // x sigma0
    fpfs.v_min = 0.8;     // x sigma_v (the code's sign of the 0.8 sigma_q term)
    fpfs.omega_v = 1.6;   // x sigma_v
    return fpfs;
  }
  std::string known;
  for (const auto& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  core::fail(core::ErrorCode::kInvalidArgument, "unknown preset \"" + name + "\"; known presets: " + known);
}

double zero_point_ratio(double mag_zero) { return std::pow(10.0, (mag_zero - 30.0) / 2.5); }

}  // namespace anacal::config
