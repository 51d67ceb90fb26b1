# The constant-shear validation of the shear estimator (simulate +-g pairs, measure, bias and fits).
anacal_core_library(validation DEPS anacal::common anacal::io anacal::config anacal::psf anacal::render anacal::sim
  anacal::fpfs anacal::analysis anacal::fit Threads::Threads)
