anacal_core_library(cosmology DEPS anacal::core)
