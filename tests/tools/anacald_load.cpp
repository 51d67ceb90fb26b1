// A bounded load run against a real anacald on 127.0.0.1 (kernel-picked port): N concurrent
// clients, each on its own connection, doing health checks, GetServerInfo, uploads (some
// cancelled mid-stream, as by a killed client), measurements of their upload and of a server
// path, and DeleteUpload. Checks: the daemon neither crashes nor hangs, every answer is OK or a
// documented RESOURCE_EXHAUSTED (queue full, spool quota) / UNAVAILABLE (draining) / CANCELLED
// (only the calls the client cancelled itself), and no byte is left in the spool afterwards.
// Not a timed test: it counts answers; every call has a generous deadline only so that a hang
// shows up as DEADLINE_EXCEEDED (a failure) instead of blocking forever.
//
// Usage: anacald_load ANACALD REFERENCE_DIR CLIENTS ROUNDS   (exit 0 = all checks passed)
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <cctype>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "anacal/core/sha256.h"
#include "anacal/io/fits_image.h"
#include "anacal/v1/info.grpc.pb.h"
#include "anacal/v1/measure.grpc.pb.h"
#include "daemon_process.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
namespace v1 = anacal::v1;

struct Tally {
  std::mutex mutex;
  std::map<std::string, std::map<int, long>> codes;  // method -> status code -> count
  std::vector<std::string> unexpected;
  std::map<std::string, long> refusals;  // "method: message" (digits dropped) of the non-OK answers
  void record(const std::string& method, const grpc::Status& s, bool cancelled_by_us = false) {
    std::lock_guard lock(mutex);
    const auto c = s.error_code();
    ++codes[method][c];
    if (c != grpc::StatusCode::OK) {
      std::string why = method + ": ";
      for (char ch : s.error_message().substr(0, 90)) why += std::isdigit(static_cast<unsigned char>(ch)) ? '#' : ch;
      ++refusals[why];
    }
    const bool fine = c == grpc::StatusCode::OK || c == grpc::StatusCode::RESOURCE_EXHAUSTED ||
                      c == grpc::StatusCode::UNAVAILABLE || (cancelled_by_us && c == grpc::StatusCode::CANCELLED);
    if (!fine && unexpected.size() < 20) unexpected.push_back(method + ": code " + std::to_string(c) + " " + s.error_message());
  }
};

// A crop of the reference field (keeps PIXSCALE and NOISEVAR), as the loopback tests use.
void write_field(const fs::path& reference, const fs::path& path, int size) {
  const anacal::io::FitsImage full = anacal::io::read_image((reference / "fpfs/isolated_exp/image.fits").string());
  anacal::core::ImageD crop(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) crop(y, x) = full.pixels(y + 100, x + 100);
  anacal::io::write_image(path.string(), crop, full.header);
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

template <typename T>
void set_deadline(grpc::ClientContext& ctx, T d) {
  ctx.set_deadline(std::chrono::system_clock::now() + d);
}

// Returns the upload id ("" unless OK). `cancel` stops after the first chunk, as a killed client.
std::string upload(v1::MeasurementService::Stub& stub, const std::string& bytes, bool cancel, Tally& tally) {
  grpc::ClientContext ctx;
  set_deadline(ctx, 120s);
  v1::UploadImageResponse response;
  auto writer = stub.UploadImage(&ctx, &response);
  v1::UploadImageRequest msg;
  msg.mutable_header()->set_file_name("field.fits");
  msg.mutable_header()->set_total_bytes(static_cast<std::int64_t>(bytes.size()));
  msg.mutable_header()->set_sha256(anacal::core::sha256_hex(bytes));
  bool open = writer->Write(msg);
  constexpr std::size_t chunk = 64 << 10;
  for (std::size_t at = 0; open && at < bytes.size(); at += chunk) {
    v1::UploadImageRequest c;
    c.set_chunk(bytes.substr(at, chunk));
    open = writer->Write(c);
    if (cancel) {
      std::this_thread::sleep_for(5ms);  // let the server start writing the .part file
      ctx.TryCancel();
      break;
    }
  }
  if (!cancel) writer->WritesDone();
  const grpc::Status s = writer->Finish();
  tally.record(cancel ? "UploadImage(cancelled)" : "UploadImage", s, cancel);
  return s.ok() ? response.upload_id() : "";
}

void measure(v1::MeasurementService::Stub& stub, const v1::MeasureImageRequest& req, const std::string& what,
             Tally& tally) {
  grpc::ClientContext ctx;
  set_deadline(ctx, 300s);
  auto reader = stub.MeasureImage(&ctx, req);
  for (v1::MeasureEvent e; reader->Read(&e);) {
  }
  tally.record(what, reader->Finish());
}

void client(int index, const std::string& target, const std::string& bytes, const fs::path& server_image, int rounds,
            Tally& tally) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a connection of its own, like a separate process
  args.SetMaxReceiveMessageSize(64 << 20);
  auto channel = grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
  auto health = grpc::health::v1::Health::NewStub(channel);
  auto info = v1::InfoService::NewStub(channel);
  auto stub = v1::MeasurementService::NewStub(channel);
  for (int r = 0; r < rounds; ++r) {
    {
      grpc::ClientContext ctx;
      set_deadline(ctx, 60s);
      grpc::health::v1::HealthCheckResponse resp;
      tally.record("Health.Check", health->Check(&ctx, {}, &resp));
    }
    {
      grpc::ClientContext ctx;
      set_deadline(ctx, 60s);
      v1::ServerInfo si;
      tally.record("GetServerInfo", info->GetServerInfo(&ctx, {}, &si));
    }
    const bool cancel = (index + r) % 5 == 4;
    const std::string id = upload(*stub, bytes, cancel, tally);
    if (!id.empty()) {
      v1::MeasureImageRequest req;
      req.set_request_id("load-" + std::to_string(index) + "-" + std::to_string(r));
      req.mutable_image()->set_upload_id(id);
      req.set_renoise(v1::RENOISE_MODE_NONE);
      req.set_threads(1);
      req.mutable_estimator()->add_overrides("bound=20");
      if ((index + r) % 2 == 0) measure(*stub, req, "MeasureImage(upload)", tally);
      grpc::ClientContext ctx;
      set_deadline(ctx, 60s);
      v1::DeleteUploadRequest del;
      del.set_upload_id(id);
      v1::DeleteUploadResponse dr;
      tally.record("DeleteUpload", stub->DeleteUpload(&ctx, del, &dr));
    }
    if ((index + r) % 3 == 0) {
      v1::MeasureImageRequest req;
      req.mutable_image()->set_server_path(server_image.string());
      req.set_renoise(v1::RENOISE_MODE_NONE);
      req.set_threads(1);
      req.mutable_estimator()->add_overrides("bound=20");
      req.mutable_output()->set_format(v1::OUTPUT_FORMAT_FITS);  // a temporary file in the spool
      measure(*stub, req, "MeasureImage(server_path)", tally);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: anacald_load ANACALD REFERENCE_DIR CLIENTS ROUNDS\n";
    return 2;
  }
  const std::string anacald = argv[1];
  const fs::path reference = argv[2];
  const int clients = std::stoi(argv[3]), rounds = std::stoi(argv[4]);
  const fs::path dir = fs::temp_directory_path() / ("anacald_load_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "root");
  const fs::path image = dir / "root" / "field.fits";
  write_field(reference, image, 192);
  const std::string bytes = read_bytes(image);
  const fs::path spool = dir / "spool", port_file = dir / "port";
  // A small spool so that the quota is reached: all clients share 127.0.0.1, i.e. one quota.
  anacal::testing::DaemonProcess daemon(
      anacald, dir,
      {"--listen", "127.0.0.1:0", "--port-file", port_file.string(), "--spool-dir", spool.string(), "--allowed-root",
       (dir / "root").string(), "--threads", "2", "--max-queued", "8", "--max-upload-bytes", "1MiB",
       "--max-spool-bytes", "8MiB", "--log-level", "warn", "--exit-timeout", "30"});
  const int port = daemon.wait_port(port_file);
  if (port <= 0) {
    std::cerr << "anacald did not start:\n" << daemon.log();
    return 1;
  }
  const std::string target = "127.0.0.1:" + std::to_string(port);
  Tally tally;
  {
    std::vector<std::jthread> threads;
    for (int i = 0; i < clients; ++i)
      threads.emplace_back([&, i] { client(i, target, bytes, image, rounds, tally); });
  }
  // After the run: still serving, and nothing left in the spool but its lock file.
  auto channel = grpc::CreateChannel(target, grpc::InsecureChannelCredentials());
  grpc::ClientContext ctx;
  set_deadline(ctx, 10s);
  grpc::health::v1::HealthCheckResponse resp;
  const grpc::Status health = grpc::health::v1::Health::NewStub(channel)->Check(&ctx, {}, &resp);
  std::int64_t left_bytes = 0;
  int left_files = 0;
  for (int attempt = 0; attempt < 200; ++attempt) {  // cancelled uploads end on the server's own threads
    left_bytes = 0;
    left_files = 0;
    for (const auto& f : fs::directory_iterator(spool)) {
      if (f.path().filename() == ".anacald-spool.lock") continue;
      ++left_files;
      std::error_code ec;
      left_bytes += static_cast<std::int64_t>(fs::file_size(f.path(), ec));
    }
    if (left_files == 0) break;
    std::this_thread::sleep_for(50ms);
  }
  daemon.signal(SIGTERM);
  const int exit_code = daemon.wait_exit();

  long requests = 0;
  std::cout << "clients " << clients << ", rounds " << rounds << "\n";
  for (const auto& [method, codes] : tally.codes) {
    std::cout << "  " << method << ":";
    for (const auto& [code, n] : codes) {
      std::cout << " code" << code << "=" << n;
      requests += n;
    }
    std::cout << "\n";
  }
  std::cout << "requests " << requests << ", unexpected " << tally.unexpected.size() << ", health after "
            << (health.ok() && resp.status() == grpc::health::v1::HealthCheckResponse::SERVING ? "SERVING" : "NOT OK")
            << ", spool left " << left_files << " files / " << left_bytes << " bytes, exit code " << exit_code << "\n";
  for (const auto& [why, n] : tally.refusals) std::cout << "  " << n << " x " << why << "\n";
  for (const auto& u : tally.unexpected) std::cout << "  unexpected: " << u << "\n";
  const bool passed = tally.unexpected.empty() && health.ok() && left_files == 0 && exit_code == 0;
  if (!passed) std::cout << daemon.log();
  fs::remove_all(dir);
  return passed ? 0 : 1;
}
