anacal_core_library(fpfs DEPS anacal::common anacal::config anacal::io Threads::Threads)
