// FITS I/O throughput of core/io on a 5000x5000 float32 image (100 MB of pixels), against plain
// stdio on the same bytes. Results and the command are recorded in docs/benchmarks.md.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "anacal/io/fits_image.h"

namespace {

constexpr std::int64_t kN = 5000;

// One temporary directory for the whole run: the image written once, the read benchmarks reuse it.
struct Workspace {
  std::filesystem::path dir;
  std::string image_path;
  std::string fits_path;
  std::uintmax_t fits_bytes = 0;
  anacal::core::ImageD image;

  Workspace() {
    std::string tmpl = "/tmp/anacal-bench-fits-XXXXXX";
    if (!::mkdtemp(tmpl.data())) std::abort();
    dir = tmpl;
    image = anacal::core::ImageD(kN, kN);
    for (std::int64_t y = 0; y < kN; ++y)
      for (std::int64_t x = 0; x < kN; ++x) image(y, x) = 1e-3 * static_cast<double>(x) - 0.5 * static_cast<double>(y % 17);
    fits_path = (dir / "input.fits").string();
    anacal::io::ImageWriteOptions opt;
    opt.pixel_type = anacal::io::PixelType::kFloat32;
    anacal::io::write_image(fits_path, image, anacal::io::Header{}, opt);
    fits_bytes = std::filesystem::file_size(fits_path);
  }
  ~Workspace() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

Workspace& ws() {
  static Workspace w;
  return w;
}

constexpr std::int64_t kPixelBytes = kN * kN * 4;

void BM_WriteImageFloat32(benchmark::State& state) {
  auto& w = ws();
  const std::string out = (w.dir / "written.fits").string();
  anacal::io::ImageWriteOptions opt;
  opt.pixel_type = anacal::io::PixelType::kFloat32;
  opt.overwrite = true;
  for (auto _ : state) anacal::io::write_image(out, w.image, anacal::io::Header{}, opt);
  state.SetBytesProcessed(state.iterations() * kPixelBytes);
}

// Baseline: convert to float32 and fwrite the same number of bytes (no header, no byte swap).
void BM_FwriteFloat32(benchmark::State& state) {
  auto& w = ws();
  const std::string out = (w.dir / "written.raw").string();
  std::vector<float> buf(static_cast<std::size_t>(kN * kN));
  for (auto _ : state) {
    for (std::size_t i = 0; i < buf.size(); ++i) buf[i] = static_cast<float>(w.image.values()[i]);
    std::FILE* f = std::fopen(out.c_str(), "wb");
    std::fwrite(buf.data(), 4, buf.size(), f);
    std::fclose(f);
  }
  state.SetBytesProcessed(state.iterations() * kPixelBytes);
}

void BM_ReadImage(benchmark::State& state) {
  auto& w = ws();
  for (auto _ : state) {
    auto img = anacal::io::read_image(w.fits_path);
    benchmark::DoNotOptimize(img.pixels.data());
  }
  state.SetBytesProcessed(state.iterations() * kPixelBytes);
}

// What measure asks of each input: the pixels, the NaN/Inf count and the file's SHA-256, in one
// pass (range 1) or through CFITSIO followed by a second read for the digest (range 0).
void BM_ReadImageWithSha256(benchmark::State& state) {
  auto& w = ws();
  anacal::io::ImageReadOptions o;
  o.single_pass = state.range(0) == 1;
  std::string sha;
  std::int64_t nonfinite = 0;
  o.file_sha256 = &sha;
  o.nonfinite_pixels = &nonfinite;
  for (auto _ : state) {
    auto img = anacal::io::read_image(w.fits_path, o);
    benchmark::DoNotOptimize(img.pixels.data());
  }
  state.SetBytesProcessed(state.iterations() * kPixelBytes);
}

// Baseline 1: fread of the whole FITS file into memory (the same bytes, no decoding).
void BM_FreadBytes(benchmark::State& state) {
  auto& w = ws();
  std::vector<char> buf(w.fits_bytes);
  for (auto _ : state) {
    std::FILE* f = std::fopen(w.fits_path.c_str(), "rb");
    const std::size_t got = std::fread(buf.data(), 1, buf.size(), f);
    std::fclose(f);
    benchmark::DoNotOptimize(got);
    benchmark::DoNotOptimize(buf.data());
  }
  state.SetBytesProcessed(state.iterations() * kPixelBytes);
}

// Baseline 2: fread plus the big-endian float32 -> double conversion read_image also does.
void BM_FreadSwapToDouble(benchmark::State& state) {
  auto& w = ws();
  std::vector<std::uint32_t> raw(static_cast<std::size_t>(kN * kN));
  const long data_start = static_cast<long>(w.fits_bytes - ((kPixelBytes + 2879) / 2880) * 2880);
  for (auto _ : state) {
    std::vector<double> out(raw.size());
    std::FILE* f = std::fopen(w.fits_path.c_str(), "rb");
    std::fseek(f, data_start, SEEK_SET);
    const std::size_t got = std::fread(raw.data(), 4, raw.size(), f);
    std::fclose(f);
    for (std::size_t i = 0; i < got; ++i) out[i] = static_cast<double>(std::bit_cast<float>(__builtin_bswap32(raw[i])));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(state.iterations() * kPixelBytes);
}

BENCHMARK(BM_WriteImageFloat32)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FwriteFloat32)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadImage)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadImageWithSha256)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FreadBytes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FreadSwapToDouble)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  ws();  // create the input before timing starts
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
