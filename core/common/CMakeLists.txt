anacal_core_library(common DEPS PkgConfig::FFTW3 Threads::Threads)
add_dependencies(anacal_common anacal_build_info)
target_include_directories(anacal_common PUBLIC "${ANACAL_GENERATED_DIR}")
