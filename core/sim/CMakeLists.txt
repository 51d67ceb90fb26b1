anacal_core_library(sim DEPS anacal::core anacal::io anacal::lensing anacal::render)
