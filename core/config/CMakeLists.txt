anacal_core_library(config DEPS anacal::core PRIVATE_DEPS yaml-cpp)
