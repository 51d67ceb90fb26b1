anacal_core_library(render DEPS anacal::core anacal::psf anacal::io PkgConfig::FFTW3 Threads::Threads)
# No errno from sqrt and no FP traps let the k-space loops vectorise; IEEE results are unchanged.
target_compile_options(anacal_render PRIVATE -fno-math-errno -fno-trapping-math)
