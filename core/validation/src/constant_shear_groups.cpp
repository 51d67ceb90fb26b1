// One group of the constant-shear test: the scenes (isolated grid, blended field), their +g/-g
// images with shared noise, and the two measurements of each image.
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/psf/moffat.h"
#include "anacal/psf/psf_factory.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/layout.h"
#include "anacal/sim/population.h"
#include "anacal/sim/source_lensing.h"
#include "anacal/validation/constant_shear.h"

namespace anacal::validation {
namespace {

using core::ErrorCode;
using Clock = std::chrono::steady_clock;

// Random streams of a group seed (one per population) and the noise fields' tags.
enum Stream : std::uint64_t { kIsolatedStream = 11, kBlendedStream = 12 };

constexpr int kRotations = 4;  // 0/45/90/135 deg: e turns by 0/90/180/270 deg, spin 2 and 4 cancel

void rotate_ellipticity(double& e1, double& e2, double angle) {
  const double c = std::cos(2 * angle), s = std::sin(2 * angle);
  const double r1 = c * e1 - s * e2, r2 = s * e1 + c * e2;
  e1 = r1;
  e2 = r2;
}

render::GalaxySpec make_spec(const sim::SourceProfile& p, double angle, double x, double y, const sim::SourceLensing& l) {
  render::GalaxySpec g;
  g.x = x;
  g.y = y;
  g.flux_disk = p.flux_disk;
  g.hlr_disk = p.hlr_disk;
  g.e1_disk = p.e1_disk;
  g.e2_disk = p.e2_disk;
  g.flux_bulge = p.flux_bulge;
  g.hlr_bulge = p.hlr_bulge;
  g.e1_bulge = p.e1_bulge;
  g.e2_bulge = p.e2_bulge;
  g.flux_point = p.flux_point;
  rotate_ellipticity(g.e1_disk, g.e2_disk, angle);
  rotate_ellipticity(g.e1_bulge, g.e2_bulge, angle);
  g.g1 = l.g1;
  g.g2 = l.g2;
  g.mu = l.mu;
  return g;
}

sim::SourceLensingModel shear_model(const EntryKey& key, int sign_index) {
  sim::ConstantShearOptions cs;
  cs.component = 1;
  cs.value = key.gamma;
  cs.kappa = key.kappa;
  cs.sign_digit = sign_index == 0 ? 1 : 0;  // xlens digits: 1 = +g, 0 = -g
  return sim::SourceLensingModel::constant_shear(cs);
}

void check_stop(const std::stop_token& stop) {
  if (stop.stop_requested()) core::fail(ErrorCode::kCancelled, "constant-shear validation cancelled");
}

sim::CatsimStandInOptions isolated_population(double mag_min, double mag_max, double hlr_min) {
  sim::CatsimStandInOptions o;
  o.hlr_min = hlr_min;
  // Keep the whole 0.5-mag bins that start in [mag_min, mag_max).
  std::vector<double> counts;
  double first = -1;
  for (std::size_t k = 0; k < o.counts_per_arcmin2.size(); ++k) {
    const double lo = o.mag_min + o.mag_bin * static_cast<double>(k);
    if (lo + 1e-9 < mag_min || lo >= mag_max) continue;
    if (first < 0) first = lo;
    counts.push_back(o.counts_per_arcmin2[k]);
  }
  if (counts.empty()) core::fail(ErrorCode::kInvalidArgument, "constant shear: the isolated magnitude range holds no population bin");
  o.mag_min = first;
  o.counts_per_arcmin2 = counts;
  return o;
}

// docs/design/fpfs.md §9.1's isolated exponentials (shape drawn like the stand-in's disks).
sim::SourceProfile anacal_grid_galaxy(core::Rng& rng, double mag_min) {
  sim::SourceProfile p;
  p.mag = mag_min + (25.0 - mag_min) * rng.uniform();
  p.flux_disk = std::pow(10.0, 0.4 * (30.0 - p.mag));
  p.hlr_disk = 0.25 + 0.35 * rng.uniform();
  const double q = 0.2 + 0.8 * rng.uniform(), beta = std::numbers::pi * rng.uniform();
  sim::ellipticity_from_axis_ratio(q, beta, p.e1_disk, p.e2_disk);
  return p;
}

}  // namespace

BlendedPlacement place_blended(const ConstantShearConfig& config, const EntryKey& e, std::span<const double> bx,
                               std::span<const double> by) {
  if (bx.size() != by.size()) core::fail(ErrorCode::kInvalidArgument, "constant shear: source x and y lists differ in length");
  const std::int64_t side = config.blended_size;
  const double s0 = static_cast<double>(side - 2 * config.margin_pixels);  // source square, pixels
  const double scale = config.pixel_scale;
  const double centre = (static_cast<double>(side) - 1) / 2;
  BlendedPlacement out;
  // Both images must hold every kept source margin_pixels inside: shrink the source square by
  // the largest stretch of theta = sqrt(mu) S(g) beta (the fixed positions stretch less).
  const sim::SourceLensing l0 = shear_model(e, 0).apply(0, 0);
  const double g = std::hypot(l0.g1, l0.g2);
  const double stretch = std::sqrt(l0.mu) * (1 + g) / std::sqrt(1 - g * g);
  const double half = s0 / 2 / stretch;
  for (std::size_t k = 0; k < bx.size(); ++k)
    if (std::fabs(bx[k]) < half && std::fabs(by[k]) < half) out.kept.push_back(k);
  const bool fixed = config.blended_positions == BlendedPositions::kFixed;
  // kFixed: the mean of the +g and -g positions, sqrt(mu/(1 - g^2)) beta (mu and |g| are the same
  // for both signs), so only the shapes differ between the images.
  const double isotropic = std::sqrt(l0.mu / (1 - g * g));
  for (int s = 0; s < 2; ++s) {
    const sim::SourceLensingModel model = shear_model(e, s);
    out.lensed[s].resize(out.kept.size());
    out.x[s].resize(out.kept.size());
    out.y[s].resize(out.kept.size());
    for (std::size_t q = 0; q < out.kept.size(); ++q) {
      const double sx = bx[out.kept[q]] * scale, sy = by[out.kept[q]] * scale;
      sim::SourceLensing& l = out.lensed[s][q];
      l = model.apply(sx, sy);
      if (fixed) {
        l.theta_x = isotropic * sx;
        l.theta_y = isotropic * sy;
      }
      out.x[s][q] = centre + l.theta_x / scale;
      out.y[s][q] = centre + l.theta_y / scale;
    }
  }
  return out;
}

struct GroupRunner::Impl {
  ConstantShearConfig config;
  std::string fingerprint;
  std::shared_ptr<const psf::Moffat> psf;
  render::Renderer renderer;
  fpfs::Estimator estimator;
  sim::CatsimStandIn isolated, blended;

  static fpfs::EstimatorOptions estimator_options(const ConstantShearConfig& c) {
    config::PsfSettings ps;
    ps.model = "moffat";
    ps.fwhm = c.psf_fwhm;
    ps.beta = c.psf_beta;
    fpfs::EstimatorOptions eo;
    eo.fpfs = c.fpfs;
    eo.psf = psf::make_psf_image(ps, c.fpfs.npix, c.pixel_scale).psf.image;
    eo.pixel_scale = c.pixel_scale;
    eo.noise_variance = c.threshold_noise_sigma > 0 ? c.threshold_noise_sigma * c.threshold_noise_sigma
                        : c.noise_sigma > 0          ? c.noise_sigma * c.noise_sigma
                                                     : c.noiseless_threshold_variance;
    eo.mag_zero = 30.0;
    return eo;
  }

  explicit Impl(const ConstantShearConfig& c)
      : config(c),
        fingerprint(validation::fingerprint(c)),
        psf(std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(c.psf_beta, c.psf_fwhm))),
        renderer(psf, render::RenderSettings{c.pixel_scale, psf::DrawMethod::kAuto, c.render_fft}),
        estimator(estimator_options(c)),
        isolated(isolated_population(c.isolated_mag_min, c.isolated_mag_max, c.isolated_hlr_min)),
        blended(sim::CatsimStandInOptions{}) {}

  std::uint64_t group_seed(int group) const { return core::stream_key(config.seed, static_cast<std::uint64_t>(group) + 1, 0x5eed); }

  bool noisy() const { return config.noise_sigma > 0; }
  bool renoising() const { return noisy() && config.renoise; }

  void add_noise(core::ImageD& image, std::uint64_t key, std::uint64_t rotation, sim::NoiseField field, int threads) const {
    if (!noisy()) return;
    sim::add_white_noise(image, {config.noise_sigma, key, rotation, field, config.noise_generator}, threads);
  }

  // Measures one image twice (forced at `centres`, then with detection) into sums[sign].
  void measure(const core::ImageD& image, const core::ImageD* noise, const std::vector<fpfs::Position>& centres,
               int sign, EntrySums& out, int threads, const std::stop_token& stop) const {
    const fpfs::Renoising renoise = noise ? fpfs::Renoising::image(*noise) : fpfs::Renoising::none();
    fpfs::ProcessOptions po;
    po.threads = threads;
    po.stop = stop;
    out.forced.add(sign, weighted(estimator.process(image, renoise, &centres, po).rows));
    out.detect.add(sign, weighted(estimator.process(image, renoise, nullptr, po).rows));
  }

  // config.unit_weight: w = 1, dw/dg = 0 on every measured row (flagged rows keep w = 0).
  std::vector<fpfs::FpfsRow> weighted(std::vector<fpfs::FpfsRow> rows) const {
    if (config.unit_weight)
      for (fpfs::FpfsRow& r : rows) {
        const bool measured = r.flag == 0;
        r.w = measured ? 1.0 : 0.0;
        r.dw_dg1 = r.dw_dg2 = 0;
      }
    return rows;
  }

  void run_isolated(int group, const std::vector<EntryKey>& entries, std::vector<EntrySums>& out, int threads,
                    const std::stop_token& stop) const {
    const int nc = config.isolated_cells, cell = config.cell_pixels;
    const std::int64_t side = static_cast<std::int64_t>(cell) * (nc + 1);
    const int cells = nc * nc, galaxies = cells / kRotations;
    const std::uint64_t key = core::stream_key(group_seed(group), kIsolatedStream);
    core::Rng rng(key, 1);
    std::vector<sim::SourceProfile> profiles(galaxies);
    std::vector<double> angles(galaxies);
    for (int k = 0; k < galaxies; ++k) {
      profiles[k] = config.isolated_anacal_grid ? anacal_grid_galaxy(rng, config.isolated_mag_min) : isolated.sample(rng);
      angles[k] = 2 * std::numbers::pi * rng.uniform();
    }
    // Cell c holds rotation c % 4 of galaxy c / 4, centred uniformly at random inside its pixel.
    std::vector<fpfs::Position> centres(cells);
    for (int c = 0; c < cells; ++c) {
      const int i = c % nc, j = c / nc;
      centres[c].x = cell * (i + 1) + (rng.uniform() - 0.5);
      centres[c].y = cell * (j + 1) + (rng.uniform() - 0.5);
    }
    std::optional<core::ImageD> noise;
    if (renoising()) {
      noise.emplace(side, side);
      add_noise(*noise, key, 0, sim::NoiseField::kRenoise, threads);
    }
    for (const EntryKey& e : entries) {
      EntrySums sums;
      sums.key = e;
      sums.galaxies = cells;
      for (int s = 0; s < 2; ++s) {
        check_stop(stop);
        const sim::SourceLensing lens = shear_model(e, s).apply(0, 0);  // about each galaxy's own centre
        std::vector<render::GalaxySpec> specs(cells);
        for (int c = 0; c < cells; ++c)
          specs[c] = make_spec(profiles[c / kRotations], angles[c / kRotations] + (c % kRotations) * std::numbers::pi / 4,
                               centres[c].x, centres[c].y, lens);
        core::ImageD image(side, side);
        render::render_catalog(specs, renderer, render::StampMode::kAuto, image, threads);
        add_noise(image, key, 0, sim::NoiseField::kImage, threads);  // the same noise in both images
        measure(image, noise ? &*noise : nullptr, centres, s, sums, threads, stop);
      }
      out.push_back(std::move(sums));
    }
  }

  void run_blended(int group, const std::vector<EntryKey>& entries, std::vector<EntrySums>& out, int threads,
                   const std::stop_token& stop) const {
    const std::int64_t side = config.blended_size;
    const double s0 = static_cast<double>(side - 2 * config.margin_pixels);  // source square, pixels
    const double scale = config.pixel_scale;
    const std::uint64_t key = core::stream_key(group_seed(group), kBlendedStream);
    core::Rng rng(key, 1);
    const double area = (s0 * scale / 60) * (s0 * scale / 60);
    const auto n = static_cast<std::size_t>(sim::poisson(config.blended_density * area, rng));
    std::vector<double> bx(n), by(n), angles(n);
    std::vector<sim::SourceProfile> profiles(n);
    for (auto& v : bx) v = (rng.uniform() - 0.5) * s0;
    for (auto& v : by) v = (rng.uniform() - 0.5) * s0;
    for (std::size_t k = 0; k < n; ++k) {
      profiles[k] = blended.sample(rng);
      angles[k] = 2 * std::numbers::pi * rng.uniform();
    }
    std::vector<core::ImageD> noise;
    if (renoising())
      for (int r = 0; r < kRotations; ++r) {
        noise.emplace_back(side, side);
        add_noise(noise.back(), key, static_cast<std::uint64_t>(r), sim::NoiseField::kRenoise, threads);
      }
    for (const EntryKey& e : entries) {
      EntrySums sums;
      sums.key = e;
      const BlendedPlacement place = place_blended(config, e, bx, by);
      const std::vector<std::size_t>& kept = place.kept;
      sums.galaxies = static_cast<std::int64_t>(kept.size()) * kRotations;
      for (int s = 0; s < 2; ++s) {
        const std::vector<sim::SourceLensing>& lensed = place.lensed[s];
        std::vector<fpfs::Position> centres(kept.size());
        for (std::size_t q = 0; q < kept.size(); ++q) {
          centres[q].x = place.x[s][q];
          centres[q].y = place.y[s][q];
        }
        for (int r = 0; r < kRotations; ++r) {
          check_stop(stop);
          std::vector<render::GalaxySpec> specs(kept.size());
          for (std::size_t q = 0; q < kept.size(); ++q)
            specs[q] = make_spec(profiles[kept[q]], angles[kept[q]] + r * std::numbers::pi / 4, centres[q].x,
                                 centres[q].y, lensed[q]);
          core::ImageD image(side, side);
          render::render_catalog(specs, renderer, render::StampMode::kAuto, image, threads);
          add_noise(image, key, static_cast<std::uint64_t>(r), sim::NoiseField::kImage, threads);
          measure(image, noise.empty() ? nullptr : &noise[r], centres, s, sums, threads, stop);
        }
      }
      out.push_back(std::move(sums));
    }
  }
};

GroupRunner::GroupRunner(const ConstantShearConfig& config) {
  validate(config);
  impl_ = new Impl(config);
}

GroupRunner::~GroupRunner() { delete impl_; }

const ConstantShearConfig& GroupRunner::config() const { return impl_->config; }
const std::string& GroupRunner::fingerprint() const { return impl_->fingerprint; }

GroupResult GroupRunner::run(int group, const std::vector<EntryKey>& entries, int threads, const std::stop_token& stop) const {
  if (group < 0) core::fail(ErrorCode::kInvalidArgument, "constant shear: group index must be >= 0");
  const auto t0 = Clock::now();
  GroupResult out;
  out.group = group;
  out.fingerprint = impl_->fingerprint;
  std::vector<EntryKey> isolated, blended;
  for (const EntryKey& e : entries) (e.population == Population::kIsolated ? isolated : blended).push_back(e);
  if (!isolated.empty()) impl_->run_isolated(group, isolated, out.entries, threads, stop);
  if (!blended.empty()) impl_->run_blended(group, blended, out.entries, threads, stop);
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

}  // namespace anacal::validation
