anacal_core_library(lensing DEPS anacal::common anacal::cosmology)
