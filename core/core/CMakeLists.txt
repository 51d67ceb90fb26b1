anacal_core_library(core DEPS PkgConfig::FFTW3 Threads::Threads)
add_dependencies(anacal_core anacal_build_info)
target_include_directories(anacal_core PUBLIC "${ANACAL_GENERATED_DIR}")
