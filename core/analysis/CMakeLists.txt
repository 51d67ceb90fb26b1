anacal_core_library(analysis DEPS anacal::common anacal::io anacal::lensing anacal::cosmology)
