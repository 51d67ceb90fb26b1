# The Gaussian covariance of the tangential shear profile (Wu et al. 2019; docs/design/lensing.md §7).
anacal_core_library(cov DEPS anacal::core anacal::cosmology anacal::halo anacal::io anacal::analysis
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
