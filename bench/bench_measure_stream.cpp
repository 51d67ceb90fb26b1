// Catalogue streaming over loopback TCP: MeasureImage on 127.0.0.1:0 with a core that returns a
// prepared catalogue (the FPFS column set: 24 float64 columns + an int64 id), so the figure is the
// RPC encoding, transport and client decoding alone. rows/s = items_per_second.
#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "measurement_service.h"

namespace {

using namespace anacal;

class PreparedCore final : public server::MeasurementCore {
 public:
  explicit PreparedCore(std::size_t rows) {
    for (int c = 0; c < 24; ++c) {
      std::vector<double> v(rows);
      for (std::size_t i = 0; i < rows; ++i) v[i] = static_cast<double>(i) * (c + 1) * 1e-3;
      outcome_.catalogue.add("col" + std::to_string(c), std::move(v));
    }
    std::vector<std::int64_t> id(rows);
    for (std::size_t i = 0; i < rows; ++i) id[i] = static_cast<std::int64_t>(i);
    outcome_.catalogue.add("id", std::move(id));
  }
  pipeline::MeasureOutcome measure(const pipeline::MeasureRequest&) override { return outcome_; }
  pipeline::MemoryEstimate estimate(const pipeline::MeasureRequest&) override { return {}; }

 private:
  pipeline::MeasureOutcome outcome_;
};

struct Loopback {
  std::filesystem::path dir;
  server::ServiceEnv env;
  std::unique_ptr<server::MeasurementServiceImpl> service;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<v1::MeasurementService::Stub> stub;
  std::string image;

  explicit Loopback(std::size_t rows) {
    dir = std::filesystem::temp_directory_path() / ("anacal-bench-stream-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir / "spool");
    env.spool_dir = dir / "spool";
    env.paths = server::PathPolicy({dir});
    env.admission = std::make_shared<server::Admission>(2, 8, 2);
    image = (dir / "img.fits").string();
    std::ofstream(image) << "x";
    service = std::make_unique<server::MeasurementServiceImpl>(env, std::make_shared<PreparedCore>(rows));
    grpc::ServerBuilder b;
    int port = 0;
    b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    b.SetMaxReceiveMessageSize(8 << 20);
    b.SetMaxSendMessageSize(8 << 20);
    b.RegisterService(service.get());
    server = b.BuildAndStart();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(8 << 20);
    stub = v1::MeasurementService::NewStub(
        grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials(), args));
  }
  ~Loopback() {
    server->Shutdown();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

// Streams `rows` rows and decodes every column into doubles on the client (as a reader would).
void BM_StreamCatalogue(benchmark::State& state) {
  const std::size_t rows = static_cast<std::size_t>(state.range(0));
  const bool raw = state.range(1) != 0;
  Loopback lb(rows);
  v1::MeasureImageRequest req;
  req.mutable_image()->set_server_path(lb.image);
  req.mutable_output()->set_raw_columns(raw);
  std::vector<double> sink(rows);
  std::int64_t received = 0;
  for (auto _ : state) {
    grpc::ClientContext ctx;
    auto reader = lb.stub->MeasureImage(&ctx, req);
    v1::MeasureEvent e;
    std::int64_t n = 0;
    while (reader->Read(&e)) {
      if (!e.has_batch()) continue;
      const auto& b = e.batch();
      for (const auto& c : b.columns()) {
        if (raw) std::memcpy(sink.data() + b.first_row(), c.raw_le().data(), std::min<std::size_t>(c.raw_le().size(), (rows - b.first_row()) * 8));
        else if (c.has_f8()) std::memcpy(sink.data() + b.first_row(), c.f8().values().data(), c.f8().values_size() * 8);
      }
      n += b.n_rows();
    }
    const grpc::Status st = reader->Finish();
    if (!st.ok() || n != static_cast<std::int64_t>(rows)) state.SkipWithError(st.error_message().c_str());
    received += n;
    benchmark::DoNotOptimize(sink.data());
  }
  state.SetItemsProcessed(received);
  state.SetBytesProcessed(received * (24 * 8 + 8));
}
BENCHMARK(BM_StreamCatalogue)->Args({200000, 0})->Args({200000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
