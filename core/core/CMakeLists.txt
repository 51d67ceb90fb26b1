anacal_core_library(core DEPS PkgConfig::FFTW3 Threads::Threads)
add_dependencies(anacal_core anacal_build_info)
target_include_directories(anacal_core PUBLIC "${ANACAL_GENERATED_DIR}")
# The fast normal generator's bits must not depend on the instruction set its runtime-dispatched
# clones use: no fused multiply-adds (and sqrt without errno, so that its loop vectorises).
set_source_files_properties(src/fast_normal.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")
