#pragma once
// A simulated field end to end (docs/design/simulation.md): sources laid out in the source plane, drawn from
// a population, given random orientations, optionally turned by 90 degrees for a twin (the whole
// scene, or each shape in place), lensed (NFW, constant shear or none; optionally with the shear
// reversed at the same image positions), rendered with the PSF as GalSim would, plus white noise
// (and an independent noise field for renoising). Everything is seeded and independent of the
// thread count.
#include <cstdint>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "anacal/core/image.h"
#include "anacal/io/header.h"
#include "anacal/io/table.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/layout.h"
#include "anacal/sim/noise.h"
#include "anacal/sim/population.h"
#include "anacal/sim/source_lensing.h"

namespace anacal::sim {

enum class PopulationKind { kCatsimStandIn, kFixed, kCatalog };

struct PopulationOptions {
  PopulationKind kind = PopulationKind::kCatsimStandIn;
  CatsimStandInOptions catsim;
  FixedOptions fixed;
  std::shared_ptr<const CatalogPopulation> catalog;  // kCatalog
};

// What the rotation-1 member of a twin pair turns by 90 degrees.
enum class TwinKind {
  kScene,  // source positions about the lens (or patch) centre and the shapes: e_T, e_X of every
           // source are kept (xlens' twin); rotation 1 has its own noise
  kShape,  // each intrinsic shape in place (e -> -e, angle + pi/2), positions and lensing kept:
           // e_T, e_X of every source flip; rotation 1 has its own noise, as for kScene
};

struct FieldOptions {
  std::int64_t nx = 5000, ny = 5000;
  double pixel_scale = 0.2;
  LayoutOptions layout;  // nx, ny and pixel_scale are taken from above
  PopulationOptions population;
  std::uint64_t seed = 0;  // galaxies (same for both members of a rotated pair)
  int rotation = 0;        // 0 or 1: member of the twin pair; 1 is turned by 90 degrees (see twin)
  TwinKind twin = TwinKind::kScene;
  // +1, or -1: the same scene lensed with (kappa, -gamma) at the +1 member's image positions (the
  // lens equation is solved with +gamma), so x, y, kappa, mu are identical and gamma, g flip. The
  // noise fields do not depend on it: both signs get the same image noise and renoising noise.
  // Constant shear: the value flips, the positions stay those of +value (sign_digit 0 instead
  // shears the positions too); no lensing: nothing to flip, the field is unchanged.
  int shear_sign = 1;
  bool random_orientation = true;
  double draw_padding_pixels = 200;  // sources whose image lies farther outside are not drawn
  double noise_sigma = 0;            // 0 = noiseless
  bool renoise_image = false;        // also make an independent pure-noise image (same sigma)
  NoiseGenerator noise_generator = NoiseGenerator::kPolar;  // of both noise fields
  int threads = 0;                   // 0 = the CPUs this process may use
  std::stop_token stop{};
};

// One simulated source, as written to the truth catalogue.
struct TruthSource {
  std::int64_t id = 0;
  double beta_x = 0, beta_y = 0;    // source plane, arcsec from the patch centre (after a scene twin's rotation)
  double x = 0, y = 0;              // image-plane centroid, 0-based pixels
  double angle = 0;                 // orientation added to the intrinsic shape, radians (incl. twin)
  SourceProfile profile;            // intrinsic light, ellipticities after the rotation
  SourceLensing lensing;            // with shear_sign -1: gamma and g reversed
  bool drawn = false;
  std::int32_t flag = 0;            // 0 drawn, 1 no primary image, 2 strong lensing, 3 outside the padded field
};

struct FieldResult {
  core::ImageD image;
  std::optional<core::ImageD> noise_image;  // renoise_image
  std::vector<TruthSource> truth;
  std::size_t drawn = 0;
  double layout_seconds = 0, lensing_seconds = 0, render_seconds = 0, noise_seconds = 0, total_seconds = 0;
};

FieldResult simulate_field(const FieldOptions& options, const SourceLensingModel& lensing, const render::Renderer& renderer);

// Truth catalogue: id, beta_x, beta_y [arcsec], x, y [pix] and the `simulate catalog` columns
// (flux_disk, hlr_disk, e1_disk, e2_disk, flux_bulge, hlr_bulge, e1_bulge, e2_bulge, flux_point,
// g1, g2, mu) so it renders again as it is, then mag, angle, kappa, gamma1, gamma2, drawn, flag.
io::Table truth_table(const std::vector<TruthSource>& truth);

// Header cards describing the options (seed, rotation, twin kind, shear sign, layout, population,
// noise, padding).
void describe_field(const FieldOptions& options, io::Header& header);

}  // namespace anacal::sim
