anacal_core_library(config DEPS anacal::common PRIVATE_DEPS yaml-cpp)
