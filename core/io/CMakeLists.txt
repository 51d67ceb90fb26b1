anacal_core_library(io DEPS anacal::common PkgConfig::CFITSIO)
