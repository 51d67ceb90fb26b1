#pragma once
// Tiny validation configurations (seconds per unit) shared by the service and loopback tests.
#include "anacal/validation/cluster_validation.h"
#include "anacal/validation/constant_shear.h"

namespace anacal::testing {

inline validation::ConstantShearConfig tiny_constant_shear(int groups) {
  validation::ConstantShearConfig c;
  c.gammas = {0.02};
  c.kappas = {0.0};
  c.populations = {validation::Population::kIsolated};
  c.groups = groups;
  c.isolated_cells = 4;
  c.isolated_mag_max = 24.0;
  c.seed = 11;
  return c;
}

inline validation::ClusterValidationConfig tiny_cluster(int realisations) {
  validation::ClusterValidationConfig c;
  c.haloes = {{2e15, 4.0}};
  c.realisations = realisations;
  c.modes = {validation::ClusterLensMode::kExact, validation::ClusterLensMode::kNoKappa};
  c.size = 400;
  c.noise_sigma = 0.1;
  c.seed = 7;
  c.bin_edges_arcsec = {8, 20, 38};
  c.kappa_edges = {0, 0.15, 0.2, 0.3, 0.5, 1.0};
  c.rmin_mpc = {0.0, 0.05};
  c.cut_radii_mpc = {0.05};  // a stored edge at 12.4 arcsec, so the 0.05 Mpc cut is per galaxy
  c.reference_rmin_mpc = 0.05;
  return c;
}

// The result text without its timing lines (the only part that differs between two runs).
inline std::string without_timings(const std::string& text) {
  std::string out;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    if (line.rfind("seconds ", 0) != 0) out += line + '\n';
    start = end + 1;
  }
  return out;
}

}  // namespace anacal::testing
