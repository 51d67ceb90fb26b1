anacal_core_library(render DEPS anacal::common anacal::psf anacal::io PkgConfig::FFTW3 Threads::Threads)
