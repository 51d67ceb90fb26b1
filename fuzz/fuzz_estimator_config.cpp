// server::layered_settings (the MeasureImage request -> Settings conversion) on an
// anacal.v1.EstimatorConfig parsed from the input bytes (unparsable bytes are skipped).
#include <google/protobuf/stubs/common.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "anacal/config/config_builder.h"
#include "fuzz_util.h"
#include "measurement_service.h"

// Protobuf logs every string field that is not UTF-8; the parse failure is all that matters.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace anacal;
  anacal::v1::EstimatorConfig estimator;
  if (!estimator.ParseFromArray(data, static_cast<int>(size))) return 0;
  static const config::Settings defaults = config::ConfigBuilder().build();
  static const std::vector<std::string> extra = {"observation.pixel_scale=0.2"};
  fuzz::expect_only_core_errors([&] { (void)server::layered_settings(defaults, estimator, {}); });
  fuzz::expect_only_core_errors([&] { (void)server::layered_settings(defaults, estimator, extra); });
  return 0;
}
