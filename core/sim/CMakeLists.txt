anacal_core_library(sim DEPS anacal::common anacal::io anacal::lensing anacal::render)
