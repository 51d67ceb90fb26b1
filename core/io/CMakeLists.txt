# zlib: the GZIP tile streams are inflated once before CFITSIO decodes them (fits_compressed.cpp).
find_package(ZLIB REQUIRED)
anacal_core_library(io DEPS anacal::core PkgConfig::CFITSIO PRIVATE_DEPS ZLIB::ZLIB yaml-cpp)
