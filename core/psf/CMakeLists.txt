anacal_core_library(psf DEPS anacal::common anacal::io anacal::config PkgConfig::FFTW3)
