find_package(Eigen3 3.4 REQUIRED NO_MODULE)
anacal_core_library(fit DEPS anacal::core anacal::lensing anacal::cosmology anacal::analysis anacal::halo
  PRIVATE_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
