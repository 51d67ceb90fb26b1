# Glue shared by anacal-cli --local and the anacald server: resolving inputs and running the core.
anacal_core_library(pipeline DEPS anacal::core anacal::io anacal::config anacal::psf anacal::fpfs anacal::mask
  anacal::sim anacal::render anacal::lensing)
