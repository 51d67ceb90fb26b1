#pragma once
// Galaxy populations (docs/design/simulation.md §2): what one source looks like before its random rotation
// and lensing. Samplers draw from any generator with `double uniform()` in [0, 1).
#include <cstdint>
#include <string>
#include <vector>

#include "anacal/io/table.h"

namespace anacal::sim {

// One source's intrinsic light: an exponential disk, a de Vaucouleurs bulge and a point source,
// each with its own flux and (for the extended parts) hlr and reduced-shear ellipticity (a-b)/(a+b)
// in the source's own frame. Zero flux means the component is absent.
struct SourceProfile {
  double mag = 0;  // total magnitude at the population's zero point
  double flux_disk = 0, hlr_disk = 0, e1_disk = 0, e2_disk = 0;
  double flux_bulge = 0, hlr_bulge = 0, e1_bulge = 0, e2_bulge = 0;
  double flux_point = 0;

  double flux() const { return flux_disk + flux_bulge + flux_point; }
  double bulge_fraction() const { return flux() > 0 ? flux_bulge / flux() : 0.0; }
};

// Reduced-shear ellipticity of an axis ratio q at position angle beta (radians, from +x towards
// +y): |g| = (1 - q)/(1 + q), (g1, g2) = |g| (cos 2 beta, sin 2 beta).
void ellipticity_from_axis_ratio(double q, double beta, double& e1, double& e2);

// The synthetic stand-in for the CatSim DC1 catalogue (docs/design/simulation.md §2.3): 238 arcmin^-2 raw,
// 53.7 arcmin^-2 at i < 25.3, per-component RMS ellipticity 0.237 (disks), LSST-like morphology mix.
struct CatsimStandInOptions {
  double mag_min = 20.0;  // left edge of the first 0.5-mag bin
  double mag_bin = 0.5;
  // Counts per arcmin^2 per bin (read from the catalogue notebook's figure, +-10%).
  std::vector<double> counts_per_arcmin2 = {0.3, 0.5, 1.0, 1.5, 2.2, 3.5, 5.0, 7.0, 9.8,
                                            13.5, 18.5, 24.5, 30.0, 36.5, 41.5, 39.5, 4.5};
  double p_disk_only = 0.698;
  double p_small_bulge = 0.199;      // B/T ~ U(0, small_bulge_max)
  double small_bulge_max = 0.1;      // the rest, p = 1 - the two above: B/T ~ U(small_bulge_max, 1)
  double pure_bulge_fraction = 0.1;  // of the big-bulge class, B/T set to exactly 1
  double size_median_arcsec = 0.30;  // disk hlr median at i = size_pivot_mag
  double size_pivot_mag = 25.0;
  double size_slope = -0.11;         // d log10(hlr) / d mag
  double size_sigma_ln = 0.45;
  double hlr_min = 0.05, hlr_max = 3.0;
  double bulge_to_disk_hlr = 0.5;
  double q_disk_min = 0.2;
  double q_bulge_min = 0.5;
  double point_source_fraction = 0.0;  // of objects with an AGN point source (<= 1% expected)
  double point_source_flux_fraction = 0.1;
  double mag_zero = 30.0;
};

class CatsimStandIn {
 public:
  explicit CatsimStandIn(CatsimStandInOptions options = {});  // kInvalidArgument on bad options
  double density_arcmin2() const { return density_; }
  const CatsimStandInOptions& options() const { return options_; }

  template <class Rng>
  SourceProfile sample(Rng& rng) const {
    double u[kUniformsPerSource];
    for (double& x : u) x = rng.uniform();
    return from_uniforms(u, rng.normal());
  }
  // Deterministic core of sample(): kUniformsPerSource U[0,1) numbers and one standard normal.
  static constexpr int kUniformsPerSource = 9;
  SourceProfile from_uniforms(const double* u, double normal) const;

 private:
  CatsimStandInOptions options_;
  std::vector<double> cumulative_;  // normalised cumulative counts per bin
  double density_ = 0;
};

// descwl-shear-sims' 'fixed' galaxies: all identical and round (docs/design/simulation.md §2.1).
enum class FixedMorphology { kExponential, kDeVaucouleurs, kBulgeDisk };
struct FixedOptions {
  FixedMorphology morphology = FixedMorphology::kExponential;
  double hlr = 0.5;
  double mag = 17.0;
  double mag_zero = 30.0;
};
SourceProfile fixed_source(const FixedOptions& options);

// A user catalogue in CatSim's format (OneDegSq.fits columns: i_ab, fluxnorm_bulge,
// fluxnorm_disk, fluxnorm_agn, a_b, a_d, b_b, b_d, pa_bulge, pa_disk; optional prob), built into
// sources as xlens does (docs/design/simulation.md §2.2). Rows are drawn with replacement.
class CatalogPopulation {
 public:
  CatalogPopulation(const io::Table& table, double mag_zero = 30.0, bool include_point_sources = true);
  std::size_t size() const { return sources_.size(); }
  const SourceProfile& source(std::size_t i) const { return sources_[i]; }

  template <class Rng>
  std::size_t sample_index(Rng& rng) const {
    return index_from_uniform(rng.uniform());
  }
  std::size_t index_from_uniform(double u) const;

 private:
  std::vector<SourceProfile> sources_;
  std::vector<double> cumulative_;  // empty = uniform weights
};

}  // namespace anacal::sim
