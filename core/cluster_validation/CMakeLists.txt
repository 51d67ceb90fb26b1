# The seed paper's cluster test: realisations (field + 90-degree twin) stored as small exact-sum
# files, merged and analysed (profiles, shear bias, response trends, NFW fits).
anacal_core_library(cluster_validation DEPS anacal::common anacal::io anacal::config anacal::lensing anacal::sim
  anacal::render anacal::psf anacal::fpfs anacal::analysis anacal::fit
  PRIVATE_DEPS anacal::cov nlohmann_json::nlohmann_json)
