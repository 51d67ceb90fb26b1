// One realisation (a field and its twin, simulated and measured in memory) and the resumable,
// shardable driver over all of them.
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>

#include "anacal/analysis/tangential.h"
#include "anacal/core/error.h"
#include "anacal/core/fast_normal.h"
#include "anacal/core/random.h"
#include "anacal/core/sha256.h"
#include "anacal/fit/nfw_model.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/lensing/nfw.h"
#include "anacal/psf/moffat.h"
#include "anacal/psf/psf_factory.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/field.h"
#include "anacal/validation/cluster_validation.h"

namespace anacal::validation {
namespace {

using core::ErrorCode;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void require(bool ok, const std::string& message) {
  if (!ok) core::fail(ErrorCode::kInvalidArgument, "cluster validation: " + message);
}

void check_edges(const std::vector<double>& edges, const std::string& name) {
  require(edges.size() >= 2, name + " needs at least 2 edges");
  for (std::size_t i = 0; i < edges.size(); ++i) {
    require(std::isfinite(edges[i]) && edges[i] >= 0, name + " must be finite and >= 0");
    if (i > 0) require(edges[i] > edges[i - 1], name + " must increase strictly");
  }
}

std::string g17(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string short_number(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

}  // namespace

std::string_view to_string(ClusterLensMode mode) { return mode == ClusterLensMode::kExact ? "exact" : "no-kappa"; }

std::string_view to_string(ClusterDesign design) {
  return design == ClusterDesign::kScene ? "scene" : "noise-cancelling";
}

ClusterDesign cluster_design_from_string(std::string_view name) {
  if (name == "scene") return ClusterDesign::kScene;
  if (name == "noise-cancelling") return ClusterDesign::kNoiseCancelling;
  core::fail(ErrorCode::kInvalidArgument, "design '" + std::string(name) + "': expected scene or noise-cancelling");
}

int cluster_member_count(const ClusterValidationConfig& config) {
  return config.design == ClusterDesign::kNoiseCancelling ? 4 : 2;
}

ClusterLensMode cluster_lens_mode_from_string(std::string_view name) {
  if (name == "exact") return ClusterLensMode::kExact;
  if (name == "no-kappa") return ClusterLensMode::kNoKappa;
  core::fail(ErrorCode::kInvalidArgument, "lens mode '" + std::string(name) + "': expected exact or no-kappa");
}

void validate_config(const ClusterValidationConfig& c) {
  require(!c.haloes.empty(), "masses: none given");
  for (const auto& h : c.haloes)
    require(std::isfinite(h.m200c_msun) && h.m200c_msun > 0 && std::isfinite(h.c200c) && h.c200c > 0,
            "masses: every M200c and c200c must be finite and > 0");
  require(c.realisations >= 1 && c.realisations <= 1000000, "realisations must be in [1, 1e6]");
  require(!c.modes.empty(), "lens modes: none given");
  require(c.size >= 128 && c.size <= 20000, "size must be in [128, 20000] pixels");
  require(c.pixel_scale > 0 && c.psf_fwhm > 0 && c.psf_beta > 1, "pixel scale, PSF FWHM > 0 and PSF beta > 1");
  require(c.density_arcmin2 > 0 && c.density_arcmin2 < 1e5, "density must be in (0, 1e5) per arcmin^2");
  require(c.noise_sigma >= 0 && std::isfinite(c.noise_sigma), "noise sigma must be >= 0");
  require(c.noiseless_threshold_variance > 0, "noiseless threshold variance must be > 0");
  require(c.z_lens > 0 && c.z_source > c.z_lens, "need 0 < z_lens < z_source");
  check_edges(c.bin_edges_arcsec, "radial bin edges");
  check_edges(c.kappa_edges, "kappa edges");
  for (double r : c.cut_radii_mpc) require(std::isfinite(r) && r > 0, "cut radii must be finite and > 0 Mpc");
  for (double r : c.rmin_mpc) require(std::isfinite(r) && r >= 0, "scale cuts must be finite and >= 0 Mpc");
  // A cut between stored edges would keep part of a stored bin's galaxies: not possible per galaxy.
  const std::vector<double> stored = stored_profile_edges(c);
  const double per_mpc = fit::NfwScaling(c.z_lens, c.z_source).arcsec_per_mpc();
  for (double r : c.rmin_mpc) {
    const double a = r * per_mpc;
    const bool on_edge = std::any_of(stored.begin(), stored.end(), [a](double e) { return std::fabs(e - a) <= 1e-9 * e; });
    require(on_edge || a <= stored.front() * (1 + 1e-9),
            "scale cut " + short_number(r) + " Mpc is neither a cut radius (cut_radii_mpc) nor a bin edge: add it to the cut "
            "radii (this changes the stored sums, so it is a new run)");
  }
  require(c.design == ClusterDesign::kScene || c.design == ClusterDesign::kNoiseCancelling, "unknown design");
  require(c.bootstrap_resamples >= 0 && c.bootstrap_resamples <= 100000, "bootstrap resamples must be in [0, 1e5]");
  require(c.mcmc_steps >= 0, "mcmc steps must be >= 0");
}

std::string cluster_fingerprint(const ClusterValidationConfig& c) {
  std::ostringstream s;
  s << "cluster-validation-v1;size=" << c.size << ";scale=" << g17(c.pixel_scale) << ";psf=" << g17(c.psf_fwhm) << ","
    << g17(c.psf_beta) << ";density=" << g17(c.density_arcmin2) << ";noise=" << g17(c.noise_sigma)
    << ";renoise=" << c.renoise << ";thrvar=" << g17(c.noiseless_threshold_variance) << ";z=" << g17(c.z_lens) << ","
    << g17(c.z_source) << ";seed=" << c.seed << ";bins=";
  for (double e : c.bin_edges_arcsec) s << g17(e) << ",";
  s << ";kappa=";
  for (double e : c.kappa_edges) s << g17(e) << ",";
  if (c.design != ClusterDesign::kScene) s << ";design=" << to_string(c.design);
  if (!c.cut_radii_mpc.empty()) {  // absent from v1 fingerprints: those stored the bins alone
    s << ";cuts=";
    for (double r : c.cut_radii_mpc) s << g17(r) << ",";
  }
  const config::FpfsSettings& f = c.fpfs;
  s << ";fpfs=" << f.preset << "," << f.npix << "," << g17(f.kmax_thres) << "," << f.bound << "," << g17(f.sigma_shapelets)
    << "," << g17(f.sigma_shapelets1) << "," << g17(f.sigma_shapelets2) << "," << g17(f.pthres) << "," << g17(f.fthres)
    << "," << g17(f.omega_r2) << "," << g17(f.r2_min) << "," << g17(f.omega_v) << "," << g17(f.v_min) << ","
    << g17(f.snr_min) << "," << g17(f.c0) << "," << (f.m00_max ? g17(*f.m00_max) : "none") << ","
    << (f.threshold_units == config::ThresholdUnits::kSigma ? "sigma" : "absolute");
  // Later options, written only when not at their default (stored results keep their fingerprint).
  if (c.render_fft != render::FftRule::kGalSim) s << ";render_fft=" << render::fft_rule_name(c.render_fft);
  if (c.noise_generator != sim::NoiseGenerator::kPolar) s << ";noise_generator=" << sim::noise_generator_name(c.noise_generator);
  return core::sha256_hex(s.str());
}

std::vector<double> stored_profile_edges(const ClusterValidationConfig& c) {
  std::vector<double> edges = c.bin_edges_arcsec;
  if (edges.size() < 2) return edges;
  const double per_mpc = fit::NfwScaling(c.z_lens, c.z_source).arcsec_per_mpc();
  for (double r : c.cut_radii_mpc) {
    const double a = r * per_mpc;
    if (!(a > edges.front() && a < edges.back())) continue;
    if (std::any_of(edges.begin(), edges.end(), [a](double e) { return std::fabs(e - a) <= 1e-9 * e; })) continue;
    edges.insert(std::upper_bound(edges.begin(), edges.end(), a), a);
  }
  return edges;
}

std::uint64_t realisation_seed(std::uint64_t seed, double mass, int realisation) {
  std::uint64_t mass_id = std::bit_cast<std::uint64_t>(mass);
  for (std::size_t i = 0; i < lensing::kPaperTable.size(); ++i)
    if (std::fabs(mass / lensing::kPaperTable[i].m200c_msun - 1) < 1e-9) mass_id = i;
  return core::stream_key(seed, mass_id, static_cast<std::uint64_t>(realisation));
}

ResponseHistogram::ResponseHistogram(std::vector<double> e)
    : edges(std::move(e)),
      count(edges.size() > 1 ? edges.size() - 1 : 0),
      sum_r(count.size()),
      sum_r2(count.size()) {}

void ResponseHistogram::add(double x, double r) {
  if (count.empty() || !(x >= edges.front()) || !(x < edges.back())) return;
  const auto it = std::upper_bound(edges.begin(), edges.end(), x);
  const std::size_t b = static_cast<std::size_t>(it - edges.begin()) - 1;
  ++count[b];
  sum_r[b].add(r);
  sum_r2[b].add(r * r);
}

ResponseHistogram& ResponseHistogram::operator+=(const ResponseHistogram& o) {
  if (edges != o.edges) core::fail(ErrorCode::kInvalidArgument, "response histograms with different edges");
  for (std::size_t b = 0; b < count.size(); ++b) {
    count[b] += o.count[b];
    sum_r[b] += o.sum_r[b];
    sum_r2[b] += o.sum_r2[b];
  }
  return *this;
}

std::vector<ClusterUnit> cluster_units(const ClusterValidationConfig& config, int shard_index, int shard_count) {
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    core::fail(ErrorCode::kInvalidArgument, "shard " + std::to_string(shard_index) + "/" + std::to_string(shard_count) +
                                                ": need 0 <= I < N");
  std::vector<ClusterUnit> units;
  std::int64_t pair = 0;
  for (int h = 0; h < static_cast<int>(config.haloes.size()); ++h)
    for (int r = 0; r < config.realisations; ++r, ++pair) {
      if (pair % shard_count != shard_index) continue;
      for (ClusterLensMode m : config.modes) units.push_back({h, r, m});
    }
  return units;
}

ClusterRealisationResult run_cluster_unit(const ClusterValidationConfig& config, const ClusterUnit& unit, int threads,
                                          std::stop_token stop) {
  validate_config(config);
  if (unit.halo < 0 || unit.halo >= static_cast<int>(config.haloes.size()) || unit.realisation < 0)
    core::fail(ErrorCode::kInvalidArgument, "cluster validation: unit out of range");
  const lensing::TableHalo& th = config.haloes[unit.halo];
  ClusterRealisationResult out;
  out.fingerprint = cluster_fingerprint(config);
  out.mass = th.m200c_msun;
  out.concentration = th.c200c;
  out.realisation = unit.realisation;
  out.mode = unit.mode;
  out.seed = realisation_seed(config.seed, th.m200c_msun, unit.realisation);
  out.host = host_name();

  const lensing::NfwHalo halo(th.m200c_msun, th.c200c, config.z_lens, config.z_source);
  sim::NfwLensingOptions lo;
  lo.no_kappa = unit.mode == ClusterLensMode::kNoKappa;
  const auto model = sim::SourceLensingModel::nfw(halo.lens(), sim::LensMode::kNfwExact, lo);
  const auto moffat = std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(config.psf_beta, config.psf_fwhm));
  render::RenderSettings rs;
  rs.pixel_scale = config.pixel_scale;
  rs.fft_rule = config.render_fft;
  const render::Renderer renderer(moffat, rs);

  config::PsfSettings ps;
  ps.model = "moffat";
  ps.fwhm = config.psf_fwhm;
  ps.beta = config.psf_beta;
  fpfs::EstimatorOptions eo;
  eo.fpfs = config.fpfs;
  eo.psf = psf::make_psf_image(ps, config.fpfs.npix, config.pixel_scale).psf.image;
  eo.pixel_scale = config.pixel_scale;
  eo.noise_variance =
      config.noise_sigma > 0 ? config.noise_sigma * config.noise_sigma : config.noiseless_threshold_variance;
  const fpfs::Estimator estimator(std::move(eo));

  const analysis::RadialBins bins(stored_profile_edges(config));
  const double centre = 0.5 * static_cast<double>(config.size - 1);  // the halo sits at the patch centre
  const bool cancelling = config.design == ClusterDesign::kNoiseCancelling;
  out.members.resize(static_cast<std::size_t>(cluster_member_count(config)));
  for (std::size_t member = 0; member < out.members.size(); ++member) {
    const int rot = static_cast<int>(member % 2);
    auto t0 = Clock::now();
    sim::FieldOptions fo;
    fo.nx = fo.ny = config.size;
    fo.pixel_scale = config.pixel_scale;
    fo.layout.density_arcmin2 = config.density_arcmin2;
    fo.seed = out.seed;
    fo.rotation = rot;
    fo.twin = cancelling ? sim::TwinKind::kShape : sim::TwinKind::kScene;
    fo.shear_sign = member < 2 ? 1 : -1;  // the image noise is keyed by (seed, rotation): shared by the signs
    fo.noise_sigma = config.noise_sigma;
    fo.noise_generator = config.noise_generator;
    fo.threads = threads;
    fo.stop = stop;
    sim::FieldResult field = sim::simulate_field(fo, model, renderer);
    out.simulate_seconds += since(t0);

    t0 = Clock::now();
    fpfs::ProcessOptions po;
    po.threads = threads;
    po.stop = stop;
    // Keyed by the rotation only, so the two shear signs share their renoising noise too.
    const std::uint64_t renoise_key = core::stream_key(out.seed, 0x72656e6fULL, rot);
    const bool renoising = config.renoise && config.noise_sigma > 0;
    // Box-Muller: the same key's deviates from that generator, made here (the estimator's seeded
    // renoising is the polar one).
    std::optional<core::ImageD> renoise_image;
    if (renoising && config.noise_generator == sim::NoiseGenerator::kBoxMuller) {
      renoise_image.emplace(config.size, config.size);
      core::add_fast_normals(renoise_key, 0, renoise_image->size(), config.noise_sigma, renoise_image->data());
    }
    const fpfs::Renoising renoise = !renoising      ? fpfs::Renoising::none()
                                    : renoise_image ? fpfs::Renoising::image(*renoise_image)
                                                    : fpfs::Renoising::seed(renoise_key);
    const fpfs::Result r = estimator.process(field.image, renoise, nullptr, po);
    ClusterMemberSums m{analysis::ProfileSums(bins), ResponseHistogram(config.bin_edges_arcsec),
                        ResponseHistogram(config.kappa_edges), static_cast<std::int64_t>(r.rows.size()),
                        static_cast<std::int64_t>(field.truth.size())};
    for (const fpfs::FpfsRow& row : r.rows) {
      const double dx = (row.x - centre) * config.pixel_scale, dy = (row.y - centre) * config.pixel_scale;
      const double r11 = row.dw_dg1 * row.e1 + row.w * row.de1_dg1;
      const double r22 = row.dw_dg2 * row.e2 + row.w * row.de2_dg2;
      const analysis::TangentialSource t = analysis::tangential(dx, dy, row.w * row.e1, row.w * row.e2, r11, r22, row.w);
      m.profile.add(t);
      const double resp = 0.5 * (r11 + r22);
      m.by_radius.add(t.theta, resp);
      // Binned by the exact model's kappa at the detected position in both modes, so that the
      // no-kappa mode shows whether the trend follows kappa (it must not).
      m.by_kappa.add(halo.lens().kappa(t.theta), resp);
    }
    out.members[member] = std::move(m);
    out.measure_seconds += since(t0);
  }
  return out;
}

ClusterRunReport run_cluster_validation(const ClusterValidationConfig& config, const ClusterRunOptions& options) {
  validate_config(config);
  const auto t0 = Clock::now();
  if (options.results_dir.empty()) core::fail(ErrorCode::kInvalidArgument, "cluster validation: no results directory");
  std::error_code ec;
  std::filesystem::create_directories(options.results_dir, ec);
  if (ec) core::fail(ErrorCode::kPermissionDenied, options.results_dir + ": cannot create (" + ec.message() + ")");
  ClusterRunReport report;
  for (const ClusterUnit& unit : cluster_units(config, options.shard_index, options.shard_count)) {
    if (options.stop.stop_requested()) core::fail(ErrorCode::kCancelled, "cluster validation: cancelled");
    bool corrupt = false;
    try {
      if (auto existing = read_cluster_result(options.results_dir, config, unit)) {
        ++report.resumed;
        if (options.progress) options.progress(unit, false, *existing);
        continue;
      }
    } catch (const core::Error& e) {
      if (e.code() != ErrorCode::kDataLoss) throw;
      corrupt = true;  // e.g. a file cut short by a crash before atomic writes, or edited by hand
    }
    const ClusterRealisationResult result = run_cluster_unit(config, unit, options.threads, options.stop);
    write_cluster_result(options.results_dir, result);
    ++report.computed;
    report.replaced_corrupt += corrupt;
    if (options.progress) options.progress(unit, true, result);
  }
  report.seconds = since(t0);
  return report;
}

std::vector<ClusterRealisationResult> load_cluster_results(const ClusterValidationConfig& config, const std::string& dir) {
  validate_config(config);
  std::vector<ClusterRealisationResult> out;
  for (const ClusterUnit& unit : cluster_units(config)) {
    try {
      if (auto r = read_cluster_result(dir, config, unit)) out.push_back(std::move(*r));
    } catch (const core::Error& e) {
      if (e.code() != ErrorCode::kDataLoss) throw;  // corrupt files are skipped (a later run redoes them)
    }
  }
  return out;
}

}  // namespace anacal::validation
