# Validation on simulations, both tests of the estimator chain in one module (namespace
# anacal::validation, headers anacal/validation/):
#   constant_shear*  the constant-shear test of the shear estimator (+-g pairs, measure, bias, fits);
#   cluster_*        the seed paper's cluster test: realisations (field + twins) stored as small
#                    exact-sum files, merged and analysed (profiles, shear bias, response trends,
#                    NFW fits).
anacal_core_library(validation DEPS anacal::core anacal::io anacal::config anacal::psf anacal::render anacal::sim
  anacal::fpfs anacal::analysis anacal::fit anacal::lensing Threads::Threads
  PRIVATE_DEPS anacal::cov nlohmann_json::nlohmann_json)
