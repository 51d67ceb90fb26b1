// FPFS estimator throughput on a 4096 x 4096 field made by tiling the 1024^2 reference image
// (isolated_exp, 225 galaxies per tile) and its noise image 4 x 4, with renoising, as AnaCal
// process_image is timed in fpfs.md §11. Reports detections/s and Mpix/s per thread count.
#include <benchmark/benchmark.h>

#include <string>

#include "anacal/fpfs/estimator.h"
#include "anacal/io/fits_image.h"
#include "anacal/psf/psf_image.h"

namespace {

using namespace anacal;

const std::string kRef = std::string(ANACAL_SHARED_DIR) + "/reference/fpfs/isolated_exp/";

core::ImageD tile(const core::ImageD& in, int times) {
  core::ImageD out(in.nx() * times, in.ny() * times);
  for (std::int64_t y = 0; y < out.ny(); ++y)
    for (std::int64_t x = 0; x < out.nx(); ++x) out(y, x) = in(y % in.ny(), x % in.nx());
  return out;
}

struct Field {
  core::ImageD image, noise;
  fpfs::Estimator estimator;
  Field()
      : image(tile(io::read_image(kRef + "image.fits").pixels, 4)),
        noise(tile(io::read_image(kRef + "noise.fits").pixels, 4)),
        estimator([] {
          fpfs::EstimatorOptions o;
          o.psf = psf::prepare_psf_image(io::read_image(kRef + "psf.fits").pixels).image;
          o.pixel_scale = 0.2;
          o.noise_variance = 0.3549;
          return o;
        }()) {}
};

const Field& field() {
  static const Field f;
  return f;
}

void BM_ProcessImage4096(benchmark::State& state) {
  const Field& f = field();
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
BENCHMARK(BM_ProcessImage4096)
    ->ArgNames({"threads", "renoise"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

void BM_EstimatorSetup(benchmark::State& state) {
  fpfs::EstimatorOptions o;
  o.psf = psf::prepare_psf_image(io::read_image(kRef + "psf.fits").pixels).image;
  o.pixel_scale = 0.2;
  o.noise_variance = 0.3549;
  for (auto _ : state) {
    fpfs::Estimator e(o);
    benchmark::DoNotOptimize(e.summary().sigmas.sigma0);
  }
}
BENCHMARK(BM_EstimatorSetup)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
