anacal_core_library(halo DEPS anacal::common anacal::cosmology)
