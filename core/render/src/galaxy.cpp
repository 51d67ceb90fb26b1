#include "anacal/render/galaxy.h"

#include <cmath>
#include <memory>
#include <sstream>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/psf/gaussian.h"

namespace anacal::render {
namespace {

[[noreturn]] void bad(std::string_view where, const std::string& what) {
  core::fail(core::ErrorCode::kInvalidArgument, std::string(where) + ": " + what);
}

void check_component(std::string_view where, const char* name, double flux, double hlr, double e1, double e2) {
  if (flux < 0) bad(where, std::string("flux_") + name + " must be >= 0, got " + core::format_significant(flux, 10));
  if (hlr < 0) bad(where, std::string("hlr_") + name + " must be >= 0, got " + core::format_significant(hlr, 10));
  if (flux > 0 && hlr == 0) bad(where, std::string("hlr_") + name + " must be > 0 when flux_" + name + " > 0");
  const double e = std::hypot(e1, e2);
  if (!(e < 1)) {
    bad(where, std::string("|e_") + name + "| = " + core::format_significant(e, 10) + " must be < 1 (e1_" + name + " = " + core::format_significant(e1, 10) + ", e2_" +
                   name + " = " + core::format_significant(e2, 10) + ")");
  }
}

}  // namespace

void validate(const GalaxySpec& g, std::string_view where) {
  const std::pair<const char*, double> fields[] = {
      {"x", g.x},           {"y", g.y},           {"flux_disk", g.flux_disk},   {"hlr_disk", g.hlr_disk},
      {"e1_disk", g.e1_disk}, {"e2_disk", g.e2_disk}, {"flux_bulge", g.flux_bulge}, {"hlr_bulge", g.hlr_bulge},
      {"e1_bulge", g.e1_bulge}, {"e2_bulge", g.e2_bulge}, {"flux_point", g.flux_point}, {"g1", g.g1},
      {"g2", g.g2},         {"mu", g.mu}};
  for (const auto& [name, value] : fields)
    if (!std::isfinite(value)) bad(where, std::string(name) + " must be finite, got " + core::format_significant(value, 10));
  check_component(where, "disk", g.flux_disk, g.hlr_disk, g.e1_disk, g.e2_disk);
  check_component(where, "bulge", g.flux_bulge, g.hlr_bulge, g.e1_bulge, g.e2_bulge);
  if (g.flux_point < 0) bad(where, "flux_point must be >= 0, got " + core::format_significant(g.flux_point, 10));
  const double shear = std::hypot(g.g1, g.g2);
  if (!(shear < 1)) bad(where, "|g| = " + core::format_significant(shear, 10) + " must be < 1 (g1 = " + core::format_significant(g.g1, 10) + ", g2 = " + core::format_significant(g.g2, 10) + ")");
  if (!(g.mu > 0)) bad(where, "mu must be > 0, got " + core::format_significant(g.mu, 10));
}

KProfilePtr make_galaxy(const GalaxySpec& g, const GSParams& gsparams) {
  std::vector<KProfilePtr> parts;
  const auto shaped = [](KProfilePtr p, double e1, double e2) {
    return e1 == 0 && e2 == 0 ? p : shear(std::move(p), e1, e2);
  };
  if (g.flux_disk > 0) parts.push_back(shaped(std::make_shared<Exponential>(g.hlr_disk, g.flux_disk, gsparams), g.e1_disk, g.e2_disk));
  if (g.flux_bulge > 0) {
    parts.push_back(shaped(std::make_shared<DeVaucouleurs>(g.hlr_bulge, g.flux_bulge, gsparams), g.e1_bulge, g.e2_bulge));
  }
  if (g.flux_point > 0) {
    parts.push_back(std::make_shared<psf::Gaussian>(kPointSourceSigma, g.flux_point, gsparams));
  }
  if (parts.empty()) return nullptr;
  KProfilePtr gal = parts.size() == 1 ? parts[0] : std::make_shared<Sum>(std::move(parts), gsparams);
  if (g.g1 == 0 && g.g2 == 0 && g.mu == 1) return gal;
  return lens(std::move(gal), g.g1, g.g2, g.mu);
}

}  // namespace anacal::render
