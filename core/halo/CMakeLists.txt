# anacal::lensing for the paper's Table (header only), the kTable concentration relation.
anacal_core_library(halo DEPS anacal::core anacal::cosmology anacal::lensing)
