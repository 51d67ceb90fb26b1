# World coordinates through Debian's wcslib (the WCS papers I-IV, SIP): pixel <-> RA/Dec, the local
# Jacobian, pixel scale and orientation. wcslib stays private: callers see anacal::wcs only.
pkg_check_modules(WCSLIB REQUIRED IMPORTED_TARGET wcslib)
anacal_core_library(wcs DEPS anacal::core anacal::io PRIVATE_DEPS PkgConfig::WCSLIB)
