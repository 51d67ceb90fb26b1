anacal_core_library(fpfs DEPS anacal::core anacal::config anacal::io anacal::psf Threads::Threads)
