// FPFS estimator throughput on 4096 x 4096 fields, with and without renoising, as AnaCal's
// process_image is timed (docs/design/fpfs.md §11; issue 3: AnaCal needs 4.94 s for a blended 4096^2 field
// with 8509 detections, single-threaded). Two fields:
//  - tiled: the 1024^2 reference image isolated_exp (225 isolated galaxies) and its noise image
//    tiled 4 x 4 (3712 detections);
//  - blended: a 4096^2 CatSim-like field from core/sim (238 sources/arcmin^2, LSST i-band noise,
//    constant shear g1 = 0.02, seed 1) with its independent renoising noise image.
// Reports detections/s and Mpix/s per thread count. BM_Tiled4096PsfGrid measures the tiled field
// with and without the reference 3x3 PSF grid (fpfs/varying_psf, edges stretched to 4096^2) as
// ProcessOptions::psf_model: the cost of a PSF varying across the field.
#include <benchmark/benchmark.h>

#include <string>

#include "anacal/fpfs/estimator.h"
#include "anacal/io/fits_image.h"
#include "anacal/psf/grid_psf.h"
#include "anacal/psf/draw.h"
#include "anacal/psf/moffat.h"
#include "anacal/psf/psf_image.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/field.h"
#include "anacal/sim/noise.h"

namespace {

using namespace anacal;

const std::string kRef = std::string(ANACAL_REFERENCE_DIR) + "/fpfs/isolated_exp/";

core::ImageD tile(const core::ImageD& in, int times) {
  core::ImageD out(in.nx() * times, in.ny() * times);
  for (std::int64_t y = 0; y < out.ny(); ++y)
    for (std::int64_t x = 0; x < out.nx(); ++x) out(y, x) = in(y % in.ny(), x % in.nx());
  return out;
}

fpfs::EstimatorOptions reference_options() {
  fpfs::EstimatorOptions o;
  o.psf = psf::prepare_psf_image(io::read_image(kRef + "psf.fits").pixels).image;
  o.pixel_scale = 0.2;
  o.noise_variance = 0.3549;
  return o;
}

struct Field {
  core::ImageD image, noise;
  fpfs::Estimator estimator;
};

const Field& tiled_field() {
  static const Field f{tile(io::read_image(kRef + "image.fits").pixels, 4), tile(io::read_image(kRef + "noise.fits").pixels, 4),
                       fpfs::Estimator(reference_options())};
  return f;
}

const Field& blended_field() {
  static const Field f = [] {
    const auto moffat = std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8));
    const render::Renderer renderer(moffat);
    sim::FieldOptions o;
    o.nx = o.ny = 4096;
    o.seed = 1;
    o.noise_sigma = sim::kLsstIBandNoiseSigma;
    o.renoise_image = true;
    sim::ConstantShearOptions cs;
    sim::FieldResult r = sim::simulate_field(o, sim::SourceLensingModel::constant_shear(cs), renderer);
    fpfs::EstimatorOptions eo = reference_options();
    eo.psf = psf::prepare_psf_image(psf::draw(*moffat, {})).image;
    eo.noise_variance = o.noise_sigma * o.noise_sigma;
    return Field{std::move(r.image), std::move(*r.noise_image), fpfs::Estimator(eo)};
  }();
  return f;
}

void process(benchmark::State& state, const Field& f) {
  const bool renoise = state.range(1) != 0;
  fpfs::ProcessOptions opt;
  opt.threads = static_cast<int>(state.range(0));
  std::size_t detections = 0;
  for (auto _ : state) {
    const fpfs::Result r = f.estimator.process(f.image, renoise ? fpfs::Renoising::image(f.noise) : fpfs::Renoising::none(),
                                               nullptr, opt);
    detections = r.rows.size();
    benchmark::DoNotOptimize(r.rows.data());
  }
  state.counters["detections"] = static_cast<double>(detections);
  state.counters["detections/s"] =
      benchmark::Counter(static_cast<double>(detections) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["Mpix/s"] =
      benchmark::Counter(static_cast<double>(f.image.size()) * 1e-6 * state.iterations(), benchmark::Counter::kIsRate);
}
void BM_Tiled4096(benchmark::State& state) { process(state, tiled_field()); }

void BM_Tiled4096PsfGrid(benchmark::State& state) {
  static const psf::GridPsf grid = [] {
    psf::GridPsfFile f = psf::read_grid_psf(std::string(ANACAL_REFERENCE_DIR) + "/fpfs/varying_psf/psf_grid.json", 64);
    psf::GridLayout layout = f.model.layout();
    layout.x_edges = layout.y_edges = {-0.5, 1364.5, 2729.5, 4095.5};
    return psf::GridPsf(layout, f.model.planes());
  }();
  const Field& f = tiled_field();
  fpfs::ProcessOptions opt;
  opt.threads = static_cast<int>(state.range(0));
  if (state.range(1) != 0) opt.psf_model = &grid;
  for (auto _ : state) {
    const fpfs::Result r = f.estimator.process(f.image, fpfs::Renoising::image(f.noise), nullptr, opt);
    benchmark::DoNotOptimize(r.rows.data());
    state.counters["detections"] = static_cast<double>(r.rows.size());
    state.counters["measure_ms"] = r.summary.measurement_seconds * 1e3;
  }
}
BENCHMARK(BM_Tiled4096PsfGrid)
    ->ArgNames({"threads", "grid"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
void BM_Blended4096(benchmark::State& state) { process(state, blended_field()); }

BENCHMARK(BM_Tiled4096)
    ->ArgNames({"threads", "renoise"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_Blended4096)
    ->ArgNames({"threads", "renoise"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

void BM_EstimatorSetup(benchmark::State& state) {
  const fpfs::EstimatorOptions o = reference_options();
  for (auto _ : state) {
    fpfs::Estimator e(o);
    benchmark::DoNotOptimize(e.summary().sigmas.sigma0);
  }
}
BENCHMARK(BM_EstimatorSetup)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
