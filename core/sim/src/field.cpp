#include "anacal/sim/field.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <string>
#include <thread>

#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/core/threads.h"
#include "anacal/render/galaxy.h"
#include "anacal/sim/noise.h"

namespace anacal::sim {
namespace {

using Clock = std::chrono::steady_clock;

// Independent random streams of one galaxy seed: the pair members share all of them.
enum Stream : std::uint64_t { kLayoutStream = 1, kPopulationStream = 2, kOrientationStream = 3 };

void rotate_ellipticity(double& e1, double& e2, double angle) {
  const double c = std::cos(2 * angle), s = std::sin(2 * angle);
  const double r1 = c * e1 - s * e2, r2 = s * e1 + c * e2;
  e1 = r1;
  e2 = r2;
}

void check_stop(const std::stop_token& stop) {
  if (stop.stop_requested()) core::fail(core::ErrorCode::kCancelled, "simulation cancelled");
}

// Runs body(begin, end) over [0, n) on up to `threads` workers in contiguous chunks.
template <class Body>
void parallel_chunks(std::size_t n, int threads, Body body) {
  const int workers = std::max(1, std::min<int>(threads, static_cast<int>(n / 256) + 1));
  const std::size_t chunk = (n + workers - 1) / workers;
  std::vector<std::jthread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back([&, w] { body(std::min(n, w * chunk), std::min(n, (w + 1) * chunk)); });
  body(0, std::min(n, chunk));
}

}  // namespace

FieldResult simulate_field(const FieldOptions& o, const SourceLensingModel& lensing, const render::Renderer& renderer) {
  const auto t0 = Clock::now();
  if (o.nx <= 0 || o.ny <= 0) core::fail(core::ErrorCode::kInvalidArgument, "field size must be positive");
  if (o.rotation != 0 && o.rotation != 1) core::fail(core::ErrorCode::kInvalidArgument, "rotation must be 0 or 1");
  if (o.twin != TwinKind::kScene && o.twin != TwinKind::kShape)
    core::fail(core::ErrorCode::kInvalidArgument, "twin must be scene or shape");
  if (o.shear_sign != 1 && o.shear_sign != -1)
    core::fail(core::ErrorCode::kInvalidArgument, "shear sign must be +1 or -1, got " + std::to_string(o.shear_sign));
  if (!(o.draw_padding_pixels >= 0)) core::fail(core::ErrorCode::kInvalidArgument, "draw padding must be >= 0");
  if (std::fabs(renderer.settings().pixel_scale - o.pixel_scale) > 1e-12 * o.pixel_scale)
    core::fail(core::ErrorCode::kInvalidArgument, "the renderer's pixel scale differs from the field's");
  const int threads = core::resolve_threads(o.threads);
  FieldResult out;

  // 1. Layout, population and orientations, each from its own stream of the galaxy seed.
  LayoutOptions lo = o.layout;
  lo.nx = o.nx;
  lo.ny = o.ny;
  lo.pixel_scale = o.pixel_scale;
  core::Rng layout_rng(o.seed, kLayoutStream), population_rng(o.seed, kPopulationStream),
      orientation_rng(o.seed, kOrientationStream);
  const std::vector<Offset> positions = make_layout(lo, layout_rng);
  std::optional<CatsimStandIn> catsim;
  if (o.population.kind == PopulationKind::kCatsimStandIn) catsim.emplace(o.population.catsim);
  if (o.population.kind == PopulationKind::kCatalog && !o.population.catalog)
    core::fail(core::ErrorCode::kInvalidArgument, "a catalogue population needs a catalogue");
  const SourceProfile fixed =
      o.population.kind == PopulationKind::kFixed ? fixed_source(o.population.fixed) : SourceProfile{};
  out.truth.resize(positions.size());
  const bool scene_twin = o.rotation == 1 && o.twin == TwinKind::kScene;
  const bool shape_twin = o.rotation == 1 && o.twin == TwinKind::kShape;
  const double twin_angle = o.rotation * std::numbers::pi / 2;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    TruthSource& t = out.truth[i];
    t.id = static_cast<std::int64_t>(i);
    switch (o.population.kind) {
      case PopulationKind::kCatsimStandIn: t.profile = catsim->sample(population_rng); break;
      case PopulationKind::kFixed: t.profile = fixed; break;
      case PopulationKind::kCatalog:
        t.profile = o.population.catalog->source(o.population.catalog->sample_index(population_rng));
        break;
    }
    const double angle = o.random_orientation ? 2 * std::numbers::pi * orientation_rng.uniform() : 0.0;
    t.angle = angle + twin_angle;
    if (shape_twin) {
      // Turned by 90 degrees in place: exactly the negated ellipticities of rotation 0, so the
      // pair's intrinsic e_T cancel to the last bit.
      rotate_ellipticity(t.profile.e1_disk, t.profile.e2_disk, angle);
      rotate_ellipticity(t.profile.e1_bulge, t.profile.e2_bulge, angle);
      t.profile.e1_disk = -t.profile.e1_disk;
      t.profile.e2_disk = -t.profile.e2_disk;
      t.profile.e1_bulge = -t.profile.e1_bulge;
      t.profile.e2_bulge = -t.profile.e2_bulge;
    } else {
      rotate_ellipticity(t.profile.e1_disk, t.profile.e2_disk, t.angle);
      rotate_ellipticity(t.profile.e1_bulge, t.profile.e2_bulge, t.angle);
    }
    t.beta_x = positions[i].dx;
    t.beta_y = positions[i].dy;
    // The scene twin: source positions turned by 90 degrees about the lens (or patch) centre, before lensing.
    if (scene_twin) rotate_quarter_turns(t.beta_x, t.beta_y, lensing.rotation_centre_x(), lensing.rotation_centre_y(), 1);
  }
  out.layout_seconds = core::seconds_since(t0);
  check_stop(o.stop);

  // 2. Lensing: image positions and (kappa, gamma, g, mu) per source.
  const auto t1 = Clock::now();
  const double cx = (static_cast<double>(o.nx) - 1) / 2, cy = (static_cast<double>(o.ny) - 1) / 2;
  const double pad = o.draw_padding_pixels;
  parallel_chunks(out.truth.size(), threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      TruthSource& t = out.truth[i];
      t.lensing = lensing.apply(t.beta_x, t.beta_y);
      if (o.shear_sign < 0) reverse_shear(t.lensing);  // after the positions were solved with +gamma
      t.x = cx + t.lensing.theta_x / o.pixel_scale;
      t.y = cy + t.lensing.theta_y / o.pixel_scale;
      t.flag = static_cast<std::int32_t>(t.lensing.drop);
      if (t.flag == 0 && (t.x < -pad || t.x > static_cast<double>(o.nx) - 1 + pad || t.y < -pad ||
                          t.y > static_cast<double>(o.ny) - 1 + pad))
        t.flag = 3;
      t.drawn = t.flag == 0 && t.profile.flux() > 0;
    }
  });
  out.lensing_seconds = core::seconds_since(t1);
  check_stop(o.stop);

  // 3. Rendering, in catalogue order (render_catalog adds stamps deterministically).
  const auto t2 = Clock::now();
  std::vector<render::GalaxySpec> specs;
  specs.reserve(out.truth.size());
  for (const TruthSource& t : out.truth) {
    if (!t.drawn) continue;
    render::GalaxySpec g;
    g.x = t.x;
    g.y = t.y;
    g.flux_disk = t.profile.flux_disk;
    g.hlr_disk = t.profile.hlr_disk;
    g.e1_disk = t.profile.e1_disk;
    g.e2_disk = t.profile.e2_disk;
    g.flux_bulge = t.profile.flux_bulge;
    g.hlr_bulge = t.profile.hlr_bulge;
    g.e1_bulge = t.profile.e1_bulge;
    g.e2_bulge = t.profile.e2_bulge;
    g.flux_point = t.profile.flux_point;
    g.g1 = t.lensing.g1;
    g.g2 = t.lensing.g2;
    g.mu = t.lensing.mu;
    specs.push_back(g);
  }
  out.image = core::ImageD(o.nx, o.ny);
  out.drawn = render::render_catalog(specs, renderer, render::StampMode::kAuto, out.image, threads).drawn;
  out.render_seconds = core::seconds_since(t2);
  check_stop(o.stop);

  // 4. Noise: the image noise and, for renoising, an independent field with the same sigma. Keyed
  // by (seed, rotation, field) only: both shear signs share them, both twins have their own.
  const auto t3 = Clock::now();
  const auto rotation = static_cast<std::uint64_t>(o.rotation);
  if (o.noise_sigma > 0) add_white_noise(out.image, {o.noise_sigma, o.seed, rotation, NoiseField::kImage, o.noise_generator}, threads);
  if (o.renoise_image) {
    out.noise_image.emplace(o.nx, o.ny);
    add_white_noise(*out.noise_image, {o.noise_sigma, o.seed, rotation, NoiseField::kRenoise, o.noise_generator}, threads);
  }
  out.noise_seconds = core::seconds_since(t3);
  out.total_seconds = core::seconds_since(t0);
  return out;
}

io::Table truth_table(const std::vector<TruthSource>& truth) {
  const std::size_t n = truth.size();
  auto col = [&](auto get) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = get(truth[i]);
    return v;
  };
  io::Table t;
  std::vector<std::int64_t> id(n);
  std::vector<std::int32_t> flag(n);
  std::vector<bool> drawn(n);
  for (std::size_t i = 0; i < n; ++i) {
    id[i] = truth[i].id;
    flag[i] = truth[i].flag;
    drawn[i] = truth[i].drawn;
  }
  t.add("id", std::move(id), "", "source index");
  t.add("beta_x", col([](const TruthSource& s) { return s.beta_x; }), "arcsec", "source-plane x from the patch centre");
  t.add("beta_y", col([](const TruthSource& s) { return s.beta_y; }), "arcsec", "source-plane y from the patch centre");
  t.add("x", col([](const TruthSource& s) { return s.x; }), "pix", "image-plane centroid x (column), 0-based");
  t.add("y", col([](const TruthSource& s) { return s.y; }), "pix", "image-plane centroid y (row), 0-based");
  t.add("flux_disk", col([](const TruthSource& s) { return s.profile.flux_disk; }), "", "intrinsic disk flux");
  t.add("hlr_disk", col([](const TruthSource& s) { return s.profile.hlr_disk; }), "arcsec", "disk half-light radius");
  t.add("e1_disk", col([](const TruthSource& s) { return s.profile.e1_disk; }), "", "disk ellipticity (a-b)/(a+b), rotated");
  t.add("e2_disk", col([](const TruthSource& s) { return s.profile.e2_disk; }), "", "disk ellipticity, rotated");
  t.add("flux_bulge", col([](const TruthSource& s) { return s.profile.flux_bulge; }), "", "intrinsic bulge flux");
  t.add("hlr_bulge", col([](const TruthSource& s) { return s.profile.hlr_bulge; }), "arcsec", "bulge half-light radius");
  t.add("e1_bulge", col([](const TruthSource& s) { return s.profile.e1_bulge; }), "", "bulge ellipticity, rotated");
  t.add("e2_bulge", col([](const TruthSource& s) { return s.profile.e2_bulge; }), "", "bulge ellipticity, rotated");
  t.add("flux_point", col([](const TruthSource& s) { return s.profile.flux_point; }), "", "point-source flux");
  t.add("g1", col([](const TruthSource& s) { return s.lensing.g1; }), "", "reduced shear applied");
  t.add("g2", col([](const TruthSource& s) { return s.lensing.g2; }), "", "reduced shear applied");
  t.add("mu", col([](const TruthSource& s) { return s.lensing.mu; }), "", "magnification applied");
  t.add("mag", col([](const TruthSource& s) { return s.profile.mag; }), "mag", "intrinsic total magnitude");
  t.add("angle", col([](const TruthSource& s) { return s.angle; }), "rad", "orientation added (incl. the twin's 90 deg)");
  t.add("kappa", col([](const TruthSource& s) { return s.lensing.kappa; }), "", "convergence at the image");
  t.add("gamma1", col([](const TruthSource& s) { return s.lensing.gamma1; }), "", "shear at the image");
  t.add("gamma2", col([](const TruthSource& s) { return s.lensing.gamma2; }), "", "shear at the image");
  std::vector<bool> solved(n);  // a FITS logical (TFORM L), like drawn
  for (std::size_t i = 0; i < n; ++i) solved[i] = truth[i].lensing.solved;
  t.add("solved", std::move(solved), "", "lens equation moved the source");
  t.add("drawn", std::move(drawn), "", "rendered into the image");
  t.add("flag", std::move(flag), "", "0 drawn, 1 no primary image, 2 strong lensing, 3 outside the padded field");
  return t;
}

void describe_field(const FieldOptions& o, io::Header& h) {
  static const char* layouts[] = {"random", "random_disk", "grid", "hex"};
  static const char* populations[] = {"catsim", "fixed", "catalog"};
  h.set("SEED", static_cast<std::int64_t>(o.seed), "galaxy seed (shared by a rotated pair)");
  h.set("ROTATION", o.rotation, "0 or 1: member of the 90-degree twin (TWINKIND)");
  h.set("TWINKIND", o.twin == TwinKind::kShape ? "shape" : "scene",
        "scene: positions+shapes turned; shape: in place");
  h.set("SHEARSIG", o.shear_sign, "-1: (kappa, -gamma) at the +1 image positions");
  h.set("NOISESEE", static_cast<std::int64_t>(o.seed), "noise from (SEED, ROTATION, field); not SHEARSIG");
  h.set("LAYOUT", layouts[static_cast<int>(o.layout.kind)], "source-plane layout");
  h.set("EXTENDR", o.layout.extend_ratio, "sampling square / image side");
  if (o.layout.kind == LayoutKind::kRandom || o.layout.kind == LayoutKind::kRandomDisk)
    h.set("DENSITY", o.layout.density_arcmin2, "[arcmin-2] mean source density");
  else
    h.set("SPACING", o.layout.spacing_arcsec, "[arcsec] lattice spacing");
  h.set("PIXCENT", o.layout.force_pixel_center, "positions forced to pixel centres");
  h.set("POPULAT", populations[static_cast<int>(o.population.kind)], "galaxy population");
  h.set("RANDORI", o.random_orientation, "random orientation U(0, 2 pi) per source");
  h.set("DRAWPAD", o.draw_padding_pixels, "[pix] draw sources up to this far outside");
  h.set("NOISESIG", o.noise_sigma, "pixel noise sigma (0: noiseless)");
  h.set("NOISEGEN", noise_generator_name(o.noise_generator), "normal generator: polar or boxmuller (simulation.md 1.4)");
  // The measurement reads NOISEVAR; a noiseless image has none (its variance must be given).
  if (o.noise_sigma > 0) h.set("NOISEVAR", o.noise_sigma * o.noise_sigma, "pixel noise variance");
}

}  // namespace anacal::sim
