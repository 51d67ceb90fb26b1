#include "anacal/fpfs/types.h"

namespace anacal::fpfs {

std::string_view mode_name(int mode) {
  static constexpr std::string_view kNames[kNumModes] = {
      "m00",     "m20",     "m22c",    "m22s",    "m40",     "m42c",    "m42s",    "m44c",
      "m44s",    "m60",     "m64c",    "m64s",    "v0",      "v1",      "v2",      "v3",
      "dv0_dg1", "dv1_dg1", "dv2_dg1", "dv3_dg1", "dv0_dg2", "dv1_dg2", "dv2_dg2", "dv3_dg2"};
  return mode >= 0 && mode < kNumModes ? kNames[mode] : std::string_view("unknown");
}

}  // namespace anacal::fpfs
