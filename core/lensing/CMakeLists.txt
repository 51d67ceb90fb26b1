anacal_core_library(lensing DEPS anacal::core anacal::cosmology)
