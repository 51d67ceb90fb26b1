// A whole simulated field (issue 4, item 9): 5000 x 5000 pixels, the default CatSim-like
// population (~77,000 sources over the 1.08x sampling square), exact NFW lensing of a 1e15 Msun
// halo, LSST i-band noise, and the independent renoising noise image. GalSim 2.8.4 needs about
// 0.9 ms per galaxy on one core here (~70 s for such a field).
#include <benchmark/benchmark.h>

#include <memory>

#include "anacal/lensing/nfw.h"
#include "anacal/psf/moffat.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/field.h"
#include "anacal/sim/noise.h"

namespace {

using namespace anacal;

// Arguments: size, threads, fast (0: GalSim FFT rule + polar noise, today's bits; 1: the opt-in
// compact FFT rule + Box-Muller noise of issue 16).
void BM_ClusterField(benchmark::State& state) {
  const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  const auto model = sim::SourceLensingModel::nfw(halo.lens(), sim::LensMode::kNfwExact, {});
  const bool fast = state.range(2) != 0;
  render::RenderSettings rs;
  rs.fft_rule = fast ? render::FftRule::kCompact : render::FftRule::kGalSim;
  const render::Renderer renderer(std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8)), rs);
  sim::FieldOptions o;
  o.nx = o.ny = state.range(0);
  o.seed = 1;
  o.noise_sigma = sim::kLsstIBandNoiseSigma;
  o.renoise_image = true;
  o.threads = static_cast<int>(state.range(1));
  o.noise_generator = fast ? sim::NoiseGenerator::kBoxMuller : sim::NoiseGenerator::kPolar;
  sim::FieldResult r;
  for (auto _ : state) {
    r = sim::simulate_field(o, model, renderer);
    benchmark::DoNotOptimize(r.image.data());
  }
  state.counters["sources"] = static_cast<double>(r.truth.size());
  state.counters["lensing_s"] = r.lensing_seconds;
  state.counters["render_s"] = r.render_seconds;
  state.counters["noise_s"] = r.noise_seconds;
  state.counters["us_per_source"] = 1e6 * r.render_seconds / static_cast<double>(r.truth.size());
}
BENCHMARK(BM_ClusterField)
    ->ArgNames({"size", "threads", "fast"})
    ->Args({5000, 1, 0})
    ->Args({5000, 2, 0})
    ->Args({5000, 1, 1})
    ->Args({5000, 2, 1})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

// The noise alone (issue 16: both fields <= 0.2 s on 2 threads): one 5000 x 5000 field of
// add_white_noise into an image allocated (and faulted in) outside the timing. Arguments: threads,
// generator (0 polar, 1 boxmuller).
void BM_NoiseField(benchmark::State& state) {
  core::ImageD image(5000, 5000);
  sim::NoiseSpec spec;
  spec.seed = 1;
  spec.generator = state.range(1) != 0 ? sim::NoiseGenerator::kBoxMuller : sim::NoiseGenerator::kPolar;
  for (auto _ : state) {
    sim::add_white_noise(image, spec, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(image.data());
  }
}
BENCHMARK(BM_NoiseField)
    ->ArgNames({"threads", "boxmuller"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
