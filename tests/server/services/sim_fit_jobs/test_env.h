#pragma once
// A ServiceEnv over a fresh temporary directory (allowed root, spool, results) and a gRPC server
// with the given services, reachable in process and on 127.0.0.1:<kernel-picked port>.
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "service_env.h"

namespace anacal::server::testing {

namespace fs = std::filesystem;

inline fs::path fresh_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  const fs::path p = fs::temp_directory_path() / ("anacal_ssfj_" + tag + "_" + std::to_string(::getpid()) + "_" +
                                                  std::to_string(counter++));
  fs::remove_all(p);
  fs::create_directories(p / "root");
  fs::create_directories(p / "spool");
  fs::create_directories(p / "results");
  return p;
}

inline std::unique_ptr<ServiceEnv> make_env(const fs::path& base, int slots = 2, int max_queued = 4) {
  auto env = std::make_unique<ServiceEnv>();
  env->paths = PathPolicy({base / "root"});
  env->spool_dir = base / "spool";
  env->results_dir = base / "results";
  env->admission = std::make_shared<Admission>(slots, max_queued, 2);
  env->cpus = 2;
  return env;
}

struct TestServer {
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  std::shared_ptr<grpc::Channel> in_process() const {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(8 << 20);
    return server->InProcessChannel(args);
  }
  std::shared_ptr<grpc::Channel> loopback() const {
    return grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  }
  ~TestServer() {
    if (server) server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  }
};

inline std::unique_ptr<TestServer> start_server(const std::vector<grpc::Service*>& services) {
  auto s = std::make_unique<TestServer>();
  grpc::ServerBuilder b;
  b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &s->port);
  b.SetMaxReceiveMessageSize(8 << 20);
  b.SetMaxSendMessageSize(8 << 20);
  for (auto* svc : services) b.RegisterService(svc);
  s->server = b.BuildAndStart();
  return s;
}

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// FITS bytes with the cards that differ between two writes of the same data blanked: DATE and
// the checksums.
inline std::string without_volatile_cards(std::string bytes) {
  for (std::size_t i = 0; i + 80 <= bytes.size(); i += 80) {
    const std::string key = bytes.substr(i, 8);
    if (key.rfind("DATE", 0) == 0 || key.rfind("CHECKSUM", 0) == 0 || key.rfind("DATASUM", 0) == 0)
      bytes.replace(i, 80, std::string(80, ' '));
  }
  return bytes;
}

}  // namespace anacal::server::testing
