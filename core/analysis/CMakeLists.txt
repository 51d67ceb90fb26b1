anacal_core_library(analysis DEPS anacal::core anacal::io anacal::lensing anacal::cosmology anacal::wcs)
