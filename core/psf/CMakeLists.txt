anacal_core_library(psf DEPS anacal::core anacal::io anacal::config PkgConfig::FFTW3 PRIVATE_DEPS nlohmann_json::nlohmann_json)
