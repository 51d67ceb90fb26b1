#pragma once
// A MeasurementService on an in-process channel or on 127.0.0.1:0, with temporary spool and
// allowed-root directories, for the handler and loopback tests.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "anacal/io/fits_image.h"
#include "measurement_service.h"
#include "temp_dir.h"

namespace anacal::server::testing {

class MockCore : public MeasurementCore {
 public:
  MOCK_METHOD(pipeline::MeasureOutcome, measure, (const pipeline::MeasureRequest&), (override));
  pipeline::MemoryEstimate estimate(const pipeline::MeasureRequest&) override { return next_estimate; }
  pipeline::MemoryEstimate next_estimate;  // what the handler sees before the work
};

using anacal::testing::TempDir;  // tests/support/temp_dir.h

struct TestServer {
  TempDir dir;
  ServiceEnv env;
  std::unique_ptr<MeasurementServiceImpl> service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;

  // `configure` may change env before the service is built.
  template <typename F>
  explicit TestServer(std::shared_ptr<MeasurementCore> core, F&& configure, bool tcp = false) {
    env.spool_dir = dir.path() / "spool";
    env.results_dir = dir.path() / "results";
    std::filesystem::create_directories(env.spool_dir);
    std::filesystem::create_directories(env.results_dir);
    std::filesystem::create_directories(dir.path() / "root");
    std::filesystem::create_directories(dir.path() / "outside");
    env.paths = PathPolicy({dir.path() / "root"});
    env.admission = std::make_shared<Admission>(2, 4, 2);
    env.cpus = 2;
    configure(env);
    service = std::make_unique<MeasurementServiceImpl>(env, std::move(core));
    grpc::ServerBuilder builder;
    builder.SetMaxReceiveMessageSize(env.limits.max_message_bytes);
    builder.SetMaxSendMessageSize(env.limits.max_message_bytes);
    if (tcp) builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(service.get());
    server = builder.BuildAndStart();
  }
  explicit TestServer(std::shared_ptr<MeasurementCore> core, bool tcp = false)
      : TestServer(std::move(core), [](ServiceEnv&) {}, tcp) {}
  ~TestServer() { server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2)); }

  std::shared_ptr<grpc::Channel> channel() {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    args.SetMaxSendMessageSize(64 << 20);
    if (port) return grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials(), args);
    return server->InProcessChannel(args);
  }
  std::unique_ptr<v1::MeasurementService::Stub> stub() { return v1::MeasurementService::NewStub(channel()); }
  std::filesystem::path root() const { return dir.path() / "root"; }
  std::filesystem::path outside() const { return dir.path() / "outside"; }
};

inline std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Uploads `bytes` as `name` in chunks; `sha` overrides the header's checksum, `total` its size.
inline grpc::Status upload(v1::MeasurementService::Stub& stub, const std::string& bytes, const std::string& name,
                           v1::UploadImageResponse* response, std::string sha = {}, std::int64_t total = -1,
                           std::size_t chunk = 64 << 10) {
  grpc::ClientContext ctx;
  v1::UploadImageResponse ignored;
  auto writer = stub.UploadImage(&ctx, response ? response : &ignored);
  v1::UploadImageRequest msg;
  auto* h = msg.mutable_header();
  h->set_file_name(name);
  h->set_total_bytes(total >= 0 ? total : static_cast<std::int64_t>(bytes.size()));
  h->set_sha256(sha.empty() ? core::sha256_hex(bytes) : sha);
  h->set_content_type("application/fits");
  writer->Write(msg);
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    v1::UploadImageRequest c;
    c.set_chunk(bytes.substr(at, chunk));
    if (!writer->Write(c)) break;
  }
  writer->WritesDone();
  return writer->Finish();
}

// Uploads `bytes` with the checksum in the header and/or the trailer (empty = left out);
// `after_trailer` sends one more chunk after the trailer.
inline grpc::Status upload_with_trailer(v1::MeasurementService::Stub& stub, const std::string& bytes,
                                        const std::string& header_sha, const std::string& trailer_sha,
                                        bool after_trailer = false) {
  grpc::ClientContext ctx;
  v1::UploadImageResponse response;
  auto writer = stub.UploadImage(&ctx, &response);
  v1::UploadImageRequest msg;
  msg.mutable_header()->set_file_name("t.fits");
  msg.mutable_header()->set_total_bytes(static_cast<std::int64_t>(bytes.size()));
  msg.mutable_header()->set_sha256(header_sha);
  writer->Write(msg);
  v1::UploadImageRequest c;
  c.set_chunk(bytes);
  writer->Write(c);
  if (!trailer_sha.empty()) {
    v1::UploadImageRequest t;
    t.mutable_trailer()->set_sha256(trailer_sha);
    writer->Write(t);
  }
  if (after_trailer) writer->Write(c);
  writer->WritesDone();
  return writer->Finish();
}

struct Events {
  std::vector<v1::MeasureEvent> all;
  grpc::Status status;
  const v1::CatalogSchema* schema() const {
    for (const auto& e : all)
      if (e.has_schema()) return &e.schema();
    return nullptr;
  }
  const v1::MeasureSummary* summary() const {
    for (const auto& e : all)
      if (e.has_summary()) return &e.summary();
    return nullptr;
  }
};

inline Events measure(v1::MeasurementService::Stub& stub, const v1::MeasureImageRequest& req,
                      std::chrono::milliseconds deadline = std::chrono::milliseconds(60000)) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + deadline);
  Events ev;
  auto reader = stub.MeasureImage(&ctx, req);
  for (v1::MeasureEvent e; reader->Read(&e);) ev.all.push_back(e);
  ev.status = reader->Finish();
  return ev;
}

}  // namespace anacal::server::testing
