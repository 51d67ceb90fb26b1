// Rendering speed (docs/benchmarks.md, "Rendering (core/render)"): microseconds per galaxy for
// GalSim-exact automatic stamps (galaxy (x) Moffat (x) pixel), next to GalSim 2.8.4's ~0.9 ms per
// galaxy (docs/design/simulation.md §6). Positions and shapes vary per iteration so no two draws are alike.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "anacal/psf/moffat.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/renderer.h"

namespace {

using namespace anacal;

// compact: the opt-in FftRule::kCompact (issue 16) instead of GalSim's 128^2 minimum.
const render::Renderer& renderer(bool compact = false) {
  static const render::Renderer r(std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8)));
  static const render::Renderer c(std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8)),
                                  render::RenderSettings{0.2, psf::DrawMethod::kAuto, render::FftRule::kCompact});
  return compact ? c : r;
}

std::vector<render::GalaxySpec> galaxies(double disk_hlr, double bulge_hlr, double bulge_fraction, int n) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> pos(100.0, 900.0), e(-0.3, 0.3), g(-0.05, 0.05);
  std::vector<render::GalaxySpec> out(n);
  for (auto& s : out) {
    s.x = pos(rng);
    s.y = pos(rng);
    s.flux_disk = disk_hlr > 0 ? 100 * (1 - bulge_fraction) : 0;
    s.hlr_disk = disk_hlr;
    s.e1_disk = e(rng);
    s.e2_disk = e(rng);
    s.flux_bulge = bulge_hlr > 0 ? 100 * (disk_hlr > 0 ? bulge_fraction : 1.0) : 0;
    s.hlr_bulge = bulge_hlr;
    s.e1_bulge = 0.5 * e(rng);
    s.e2_bulge = 0.5 * e(rng);
    s.g1 = g(rng);
    s.g2 = g(rng);
    s.mu = 1.05;
  }
  return out;
}

// One automatic stamp per iteration: build the profile, size the stamp, draw it.
void draw_stamps(benchmark::State& state, double disk_hlr, double bulge_hlr, double bulge_fraction, bool compact = false) {
  const auto specs = galaxies(disk_hlr, bulge_hlr, bulge_fraction, 256);
  for (const auto& s : specs) (void)renderer(compact).draw_stamp(*render::make_galaxy(s), s.x, s.y);  // tables, plans
  std::size_t i = 0;
  double pixels = 0, fft = 0;
  for (auto _ : state) {
    const render::GalaxySpec& s = specs[i++ % specs.size()];
    const render::Stamp stamp = renderer(compact).draw_stamp(*render::make_galaxy(s), s.x, s.y);
    pixels += static_cast<double>(stamp.image.size());
    fft += stamp.fft_size;
    benchmark::DoNotOptimize(stamp.image.data());
  }
  state.counters["stamp_px"] = std::sqrt(pixels / static_cast<double>(state.iterations()));
  state.counters["fft"] = fft / static_cast<double>(state.iterations());
  state.counters["galaxies/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_FaintExponential(benchmark::State& s) { draw_stamps(s, 0.3, 0, 0); }
void BM_BrightExponential(benchmark::State& s) { draw_stamps(s, 1.5, 0, 0); }
void BM_DeVaucouleurs(benchmark::State& s) { draw_stamps(s, 0, 0.3, 1); }
void BM_BulgePlusDisk(benchmark::State& s) { draw_stamps(s, 0.5, 0.25, 0.3); }
void BM_FaintExponentialCompact(benchmark::State& s) { draw_stamps(s, 0.3, 0, 0, true); }
void BM_BrightExponentialCompact(benchmark::State& s) { draw_stamps(s, 1.5, 0, 0, true); }
void BM_DeVaucouleursCompact(benchmark::State& s) { draw_stamps(s, 0, 0.3, 1, true); }
void BM_BulgePlusDiskCompact(benchmark::State& s) { draw_stamps(s, 0.5, 0.25, 0.3, true); }
BENCHMARK(BM_FaintExponential)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FaintExponentialCompact)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BrightExponentialCompact)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DeVaucouleursCompact)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BulgePlusDiskCompact)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BrightExponential)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DeVaucouleurs)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BulgePlusDisk)->Unit(benchmark::kMicrosecond);

// A 1000 x 1000 field of 2636 galaxies (GalSim's measured case, docs/design/simulation.md §6): 70% disks
// (hlr 0.3"), 30% with a bulge (B/T 0.3, bulge hlr 0.2"), stamps added in catalogue order.
void BM_RenderField(benchmark::State& state) {
  auto specs = galaxies(0.3, 0, 0, 2636);
  const auto bulgy = galaxies(0.3, 0.2, 0.3, 2636);
  for (std::size_t i = 0; i < specs.size(); i += 10)
    for (std::size_t k = i; k < std::min(i + 3, specs.size()); ++k) specs[k] = bulgy[k];
  core::ImageD field(1000, 1000);
  for (auto _ : state) {
    std::fill(field.values().begin(), field.values().end(), 0.0);
    render::render_catalog(specs, renderer(state.range(1) != 0), render::StampMode::kAuto, field, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(field.data());
  }
  state.counters["galaxies/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * specs.size()), benchmark::Counter::kIsRate);
}
// Arguments: threads, compact (0: GalSim's FFT sizes, 1: FftRule::kCompact).
BENCHMARK(BM_RenderField)
    ->ArgNames({"threads", "compact"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
