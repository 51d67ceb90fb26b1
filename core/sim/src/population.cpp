#include "anacal/sim/population.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "anacal/core/error.h"

namespace anacal::sim {
namespace {

using core::ErrorCode;

double flux_of(double mag, double mag_zero) { return std::pow(10.0, 0.4 * (mag_zero - mag)); }

std::size_t pick(const std::vector<double>& cumulative, double u) {
  const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), u);
  return std::min<std::size_t>(static_cast<std::size_t>(it - cumulative.begin()), cumulative.size() - 1);
}

std::vector<double> normalised_cumulative(const std::vector<double>& weights, const char* what) {
  std::vector<double> c(weights.size());
  double total = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (!(weights[i] >= 0) || !std::isfinite(weights[i]))
      core::fail(ErrorCode::kInvalidArgument, std::string(what) + " must be finite and >= 0 (entry " + std::to_string(i) + ")");
    total += weights[i];
    c[i] = total;
  }
  if (!(total > 0)) core::fail(ErrorCode::kInvalidArgument, std::string(what) + " must not all be zero");
  for (double& x : c) x /= total;
  return c;
}

}  // namespace

void ellipticity_from_axis_ratio(double q, double beta, double& e1, double& e2) {
  const double g = (1.0 - q) / (1.0 + q);
  e1 = g * std::cos(2.0 * beta);
  e2 = g * std::sin(2.0 * beta);
}

CatsimStandIn::CatsimStandIn(CatsimStandInOptions options) : options_(std::move(options)) {
  const auto& o = options_;
  auto require = [](bool ok, const std::string& what) {
    if (!ok) core::fail(ErrorCode::kInvalidArgument, "catsim population: " + what);
  };
  require(!o.counts_per_arcmin2.empty(), "the magnitude histogram is empty");
  require(o.mag_bin > 0, "mag_bin must be > 0");
  require(o.p_disk_only >= 0 && o.p_small_bulge >= 0 && o.p_disk_only + o.p_small_bulge <= 1,
          "morphology probabilities must be >= 0 and sum to <= 1");
  require(o.small_bulge_max > 0 && o.small_bulge_max < 1, "small_bulge_max must be in (0, 1)");
  require(o.pure_bulge_fraction >= 0 && o.pure_bulge_fraction <= 1, "pure_bulge_fraction must be in [0, 1]");
  require(o.size_median_arcsec > 0 && o.size_sigma_ln >= 0, "size median must be > 0 and sigma_ln >= 0");
  require(o.hlr_min > 0 && o.hlr_max > o.hlr_min, "hlr clip range must satisfy 0 < hlr_min < hlr_max");
  require(o.bulge_to_disk_hlr > 0, "bulge_to_disk_hlr must be > 0");
  require(o.q_disk_min > 0 && o.q_disk_min <= 1 && o.q_bulge_min > 0 && o.q_bulge_min <= 1,
          "minimum axis ratios must be in (0, 1]");
  require(o.point_source_fraction >= 0 && o.point_source_fraction <= 1, "point_source_fraction must be in [0, 1]");
  require(o.point_source_flux_fraction > 0 && o.point_source_flux_fraction < 1,
          "point_source_flux_fraction must be in (0, 1)");
  cumulative_ = normalised_cumulative(o.counts_per_arcmin2, "catsim magnitude counts");
  density_ = 0;
  for (double c : o.counts_per_arcmin2) density_ += c;
}

SourceProfile CatsimStandIn::from_uniforms(const double* u, double normal) const {
  const auto& o = options_;
  SourceProfile s;
  // 1. Magnitude: histogram bin, then uniform within it.
  const std::size_t bin = pick(cumulative_, u[0]);
  s.mag = o.mag_min + o.mag_bin * (static_cast<double>(bin) + u[1]);
  const double flux = flux_of(s.mag, o.mag_zero);
  // 2. Morphology: bulge-to-total flux ratio.
  double bt = 0;
  if (u[2] >= o.p_disk_only + o.p_small_bulge) {
    bt = u[4] < o.pure_bulge_fraction ? 1.0 : o.small_bulge_max + (1.0 - o.small_bulge_max) * u[3];
  } else if (u[2] >= o.p_disk_only) {
    bt = o.small_bulge_max * u[3];
  }
  // 3. Sizes: log-normal disk hlr about the size-magnitude relation; pure bulges use that law.
  const double median = o.size_median_arcsec * std::pow(10.0, o.size_slope * (s.mag - o.size_pivot_mag));
  const double hlr = std::clamp(median * std::exp(o.size_sigma_ln * normal), o.hlr_min, o.hlr_max);
  // 4. Shapes with a common position angle (the field's random rotation supersedes it).
  const double beta = std::numbers::pi * u[7];
  const double q_disk = o.q_disk_min + (1.0 - o.q_disk_min) * u[5];
  const double q_bulge = o.q_bulge_min + (1.0 - o.q_bulge_min) * u[6];
  // 5. Optional AGN point source taking a fixed fraction of the flux.
  const double point = u[8] < o.point_source_fraction ? o.point_source_flux_fraction : 0.0;
  const double extended = flux * (1.0 - point);
  s.flux_point = flux * point;
  if (bt < 1.0) {
    s.flux_disk = extended * (1.0 - bt);
    s.hlr_disk = hlr;
    ellipticity_from_axis_ratio(q_disk, beta, s.e1_disk, s.e2_disk);
  }
  if (bt > 0.0) {
    s.flux_bulge = extended * bt;
    s.hlr_bulge = bt < 1.0 ? o.bulge_to_disk_hlr * hlr : hlr;
    ellipticity_from_axis_ratio(q_bulge, beta, s.e1_bulge, s.e2_bulge);
  }
  return s;
}

SourceProfile fixed_source(const FixedOptions& o) {
  if (!(o.hlr > 0) || !std::isfinite(o.mag))
    core::fail(ErrorCode::kInvalidArgument, "fixed population: hlr must be > 0 and mag finite");
  SourceProfile s;
  s.mag = o.mag;
  const double flux = flux_of(o.mag, o.mag_zero);
  switch (o.morphology) {
    case FixedMorphology::kExponential:
      s.flux_disk = flux;
      s.hlr_disk = o.hlr;
      break;
    case FixedMorphology::kDeVaucouleurs:
      s.flux_bulge = flux;
      s.hlr_bulge = o.hlr;
      break;
    case FixedMorphology::kBulgeDisk:
      s.flux_disk = s.flux_bulge = 0.5 * flux;
      s.hlr_disk = s.hlr_bulge = o.hlr;
      break;
  }
  return s;
}

CatalogPopulation::CatalogPopulation(const io::Table& table, double mag_zero, bool include_point_sources) {
  for (const char* name : {"i_ab", "fluxnorm_bulge", "fluxnorm_disk", "a_b", "a_d", "b_b", "b_d", "pa_bulge", "pa_disk"})
    if (!table.find(name))
      core::fail(ErrorCode::kInvalidArgument, std::string("CatSim catalogue: missing column '") + name + "'");
  const auto mag = table.as_double("i_ab");
  const auto fb = table.as_double("fluxnorm_bulge"), fd = table.as_double("fluxnorm_disk");
  const auto fa = table.find("fluxnorm_agn") ? table.as_double("fluxnorm_agn") : std::vector<double>(mag.size(), 0.0);
  const auto ab = table.as_double("a_b"), ad = table.as_double("a_d"), bb = table.as_double("b_b"), bd = table.as_double("b_d");
  const auto pab = table.as_double("pa_bulge"), pad = table.as_double("pa_disk");
  const double deg = std::numbers::pi / 180.0;
  sources_.reserve(mag.size());
  for (std::size_t i = 0; i < mag.size(); ++i) {
    const std::string row = "CatSim catalogue row " + std::to_string(i) + ": ";
    const double agn = include_point_sources ? fa[i] : 0.0;
    const double norm = fb[i] + fd[i] + agn;
    if (!std::isfinite(mag[i]) || !(norm > 0) || fb[i] < 0 || fd[i] < 0 || agn < 0)
      core::fail(ErrorCode::kInvalidArgument, row + "needs a finite i_ab and non-negative fluxnorms with a positive sum");
    SourceProfile s;
    s.mag = mag[i];
    const double flux = flux_of(mag[i], mag_zero);
    if (fd[i] > 0) {
      if (!(ad[i] > 0 && bd[i] > 0 && bd[i] <= ad[i])) core::fail(ErrorCode::kInvalidArgument, row + "disk needs 0 < b_d <= a_d");
      s.flux_disk = flux * fd[i] / norm;
      s.hlr_disk = std::sqrt(ad[i] * bd[i]);
      ellipticity_from_axis_ratio(bd[i] / ad[i], pad[i] * deg, s.e1_disk, s.e2_disk);
    }
    if (fb[i] > 0) {
      if (!(ab[i] > 0 && bb[i] > 0 && bb[i] <= ab[i])) core::fail(ErrorCode::kInvalidArgument, row + "bulge needs 0 < b_b <= a_b");
      s.flux_bulge = flux * fb[i] / norm;
      s.hlr_bulge = std::sqrt(ab[i] * bb[i]);
      ellipticity_from_axis_ratio(bb[i] / ab[i], pab[i] * deg, s.e1_bulge, s.e2_bulge);
    }
    s.flux_point = flux * agn / norm;
    sources_.push_back(s);
  }
  if (sources_.empty()) core::fail(ErrorCode::kInvalidArgument, "CatSim catalogue has no rows");
  if (table.find("prob")) cumulative_ = normalised_cumulative(table.as_double("prob"), "CatSim 'prob' column");
}

std::size_t CatalogPopulation::index_from_uniform(double u) const {
  if (cumulative_.empty())
    return std::min<std::size_t>(static_cast<std::size_t>(u * static_cast<double>(sources_.size())), sources_.size() - 1);
  return pick(cumulative_, u);
}

}  // namespace anacal::sim
