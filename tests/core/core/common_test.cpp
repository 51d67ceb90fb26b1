#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <thread>
#include <vector>

#include "anacal/core/chunk_worker.h"
#include "anacal/core/detail/sha256_blocks.h"
#include "anacal/core/error.h"
#include "anacal/core/fft.h"
#include "anacal/core/sha256.h"
#include "anacal/core/threads.h"
#include "anacal/core/version.h"

namespace anacal::core {
namespace {

TEST(Sha256, MatchesFips180Vectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  Sha256 million;
  const std::string chunk(1000, 'a');
  for (int i = 0; i < 1000; ++i) million.update(chunk);
  EXPECT_EQ(million.hex_digest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Updates of odd sizes cross block boundaries in every way; the known-answer vectors above do not.
TEST(Sha256, ChunkingDoesNotChangeTheDigest) {
  std::string data(10'000, '\0');
  std::uint32_t x = 12345;
  for (auto& c : data) c = static_cast<char>((x = x * 1664525u + 1013904223u) >> 24);
  const std::string whole = sha256_hex(data);
  for (std::size_t step : {1u, 3u, 63u, 64u, 65u, 1000u}) {
    Sha256 h;
    for (std::size_t i = 0; i < data.size(); i += step) h.update(std::string_view(data).substr(i, step));
    EXPECT_EQ(h.hex_digest(), whole) << "step " << step;
  }
}

// The SHA-extension path must agree with the portable one block for block (skipped on CPUs without it).
TEST(Sha256, HardwareBlocksMatchPortable) {
  const auto hw = sha256_detail::hardware_compress();
  if (!hw) GTEST_SKIP() << "no SHA extensions on this CPU";
  std::vector<std::uint8_t> data(64 * 37);
  std::uint32_t x = 99;
  for (auto& b : data) b = static_cast<std::uint8_t>((x = x * 1664525u + 1013904223u) >> 24);
  for (std::size_t blocks : {1u, 2u, 37u}) {
    sha256_detail::State a = {1, 2, 3, 4, 5, 6, 7, 0xffffffffu}, b = a;
    sha256_detail::compress_portable(a, data.data(), blocks);
    hw(b, data.data(), blocks);
    EXPECT_EQ(a, b) << blocks << " blocks";
  }
}

TEST(ChunkWorker, ConsumesInOrderAndRecyclesBuffers) {
  std::string seen;
  ChunkWorker worker([&](const std::string& c) { seen += c; }, 2);
  std::string expected;
  for (int i = 0; i < 200; ++i) {
    std::string chunk = worker.recycled();
    EXPECT_TRUE(chunk.empty());
    chunk = std::to_string(i) + ",";
    expected += chunk;
    worker.push(std::move(chunk));
  }
  worker.finish();
  EXPECT_EQ(seen, expected);
  EXPECT_GE(worker.recycled().capacity(), 2u);
}

TEST(ChunkWorker, TheConsumersErrorReachesTheProducer) {
  ChunkWorker worker([](const std::string& c) {
    if (c == "bad") fail(ErrorCode::kResourceExhausted, "disk full");
  });
  worker.push("good");
  worker.push("bad");
  try {
    for (int i = 0; i < 100; ++i) worker.push("more");  // the error surfaces here or in finish()
    worker.finish();
    FAIL() << "expected the consumer's error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kResourceExhausted);
  }
}

TEST(Sha256, MissingFileIsNotFound) {
  try {
    sha256_file_hex("/nonexistent/anacal/file.fits");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/anacal/file.fits"), std::string::npos);
  }
}

TEST(Threads, FollowTheAffinityMask) {
  const int cpus = available_cpus();
  EXPECT_GE(cpus, 1);
  EXPECT_LE(static_cast<unsigned>(cpus), std::max(1u, std::thread::hardware_concurrency()));
  EXPECT_EQ(resolve_threads(0), cpus);
  EXPECT_EQ(resolve_threads(3), 3);
}

// A CPU quota (docker --cpus, a Kubernetes CPU limit) caps the threads like the affinity mask:
// cpu.max "150000 100000" is 1.5 CPUs -> 2 threads; "max" is no quota; junk is ignored.
TEST(Threads, CgroupCpuMaxGivesTheQuotaRoundedUp) {
  EXPECT_EQ(cpus_from_cpu_max("200000 100000"), 2);
  EXPECT_EQ(cpus_from_cpu_max("150000 100000\n"), 2);
  EXPECT_EQ(cpus_from_cpu_max("50000 100000"), 1);
  EXPECT_EQ(cpus_from_cpu_max("1000 100000"), 1);
  EXPECT_EQ(cpus_from_cpu_max("800000 100000"), 8);
  EXPECT_EQ(cpus_from_cpu_max("max 100000"), std::nullopt);
  EXPECT_EQ(cpus_from_cpu_max(""), std::nullopt);
  EXPECT_EQ(cpus_from_cpu_max("100000"), std::nullopt);
  EXPECT_EQ(cpus_from_cpu_max("abc 100000"), std::nullopt);
  EXPECT_EQ(cpus_from_cpu_max("100000 0"), std::nullopt);
  EXPECT_EQ(cpus_from_cpu_max("-1 100000"), std::nullopt);
}

TEST(Fft2D, RoundTripAndKnownMode) {
  const int ny = 12, nx = 16;
  const Fft2D& fft = Fft2D::get(ny, nx);
  EXPECT_EQ(&fft, &Fft2D::get(ny, nx)) << "plans must be cached";
  auto real = fft.make_real();
  auto half = fft.make_half();
  // A single cosine mode along x with frequency 3 and along y with frequency 2.
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x)
      real[y * nx + x] = std::cos(2 * std::numbers::pi * (3.0 * x / nx + 2.0 * y / ny));
  fft.forward(real.data(), half.data());
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < fft.nkx(); ++i) {
      const double expected = (i == 3 && j == 2) ? nx * ny / 2.0 : 0.0;
      EXPECT_NEAR(std::abs(half[j * fft.nkx() + i]), expected, 1e-9) << j << "," << i;
    }
  }
  auto back = fft.make_real();
  fft.inverse(half.data(), back.data());
  for (int p = 0; p < nx * ny; ++p) EXPECT_NEAR(back[p] / (nx * ny), real[p], 1e-12);
}

TEST(Fft2D, ConcurrentExecutionGivesIdenticalResults) {
  const Fft2D& fft = Fft2D::get(64, 64);
  auto input = fft.make_real();
  for (std::size_t p = 0; p < input.size(); ++p) input[p] = std::sin(0.37 * p) + 0.01 * p;
  auto reference = fft.make_half();
  fft.forward(input.data(), reference.data());
  std::vector<std::thread> threads;
  std::vector<int> mismatches(4, 0);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      auto out = fft.make_half();
      for (int rep = 0; rep < 50; ++rep) {
        fft.forward(input.data(), out.data());
        for (std::size_t p = 0; p < out.size(); ++p) mismatches[t] += out[p] != reference[p];
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int m : mismatches) EXPECT_EQ(m, 0);
}

TEST(Fft2D, RejectsDegenerateSizes) { EXPECT_THROW(Fft2D::get(1, 64), Error); }

TEST(Version, IdentifiesProductAndLibraries) {
  EXPECT_EQ(product_version(), "0.1.0");
  EXPECT_FALSE(git_revision().empty());
  EXPECT_NE(fftw_library_version().find("fftw-3"), std::string::npos);
  EXPECT_EQ(to_string(ErrorCode::kDataLoss), "DATA_LOSS");
}

}  // namespace
}  // namespace anacal::core

#include "anacal/core/random.h"

namespace anacal::core {
namespace {

TEST(Random, Mix64KnownValuesAndStreamsAreDistinct) {
  // splitmix64's first outputs for state 0 (the generator's published sequence starts here).
  EXPECT_EQ(mix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_NE(stream_key(1, 0), stream_key(1, 1));
  EXPECT_NE(stream_key(1, 0), stream_key(2, 0));
  EXPECT_NE(stream_key(1, 0, 0), stream_key(1, 0, 1));
}

TEST(Random, CounterRngIsAPureFunctionWithNormalMoments) {
  const CounterRng a(42, 7), b(42, 7), c(42, 8);
  EXPECT_EQ(a.bits(12345), b.bits(12345));
  EXPECT_NE(a.bits(12345), c.bits(12345));
  double s = 0, s2 = 0, s4 = 0, su = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    double x, y;
    a.normal_pair(i, x, y);
    s += x + y;
    s2 += x * x + y * y;
    s4 += x * x * x * x + y * y * y * y;
    su += a.uniform(i);
  }
  EXPECT_NEAR(s / (2 * n), 0.0, 0.01);
  EXPECT_NEAR(s2 / (2 * n), 1.0, 0.01);
  EXPECT_NEAR(s4 / (2 * n), 3.0, 0.05);
  EXPECT_NEAR(su / n, 0.5, 0.005);
}

TEST(Random, RngIsReproducibleAndUniform) {
  Rng a(2026), b(2026), c(2027);
  int same = 0;
  double s = 0, s2 = 0;
  for (int i = 0; i < 100000; ++i) {
    const double u = a.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    same += u == b.uniform();
    c.uniform();
    const double z = a.normal();
    b.normal();
    s += z;
    s2 += z * z;
  }
  EXPECT_EQ(same, 100000);
  EXPECT_NEAR(s / 1e5, 0.0, 0.015);
  EXPECT_NEAR(s2 / 1e5, 1.0, 0.02);
  Rng d(2026);
  Rng e(2026, 1);
  EXPECT_NE(d.next(), e.next());
}

}  // namespace
}  // namespace anacal::core
