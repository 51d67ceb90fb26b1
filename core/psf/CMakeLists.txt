anacal_core_library(psf DEPS anacal::core anacal::io anacal::config PkgConfig::FFTW3)
