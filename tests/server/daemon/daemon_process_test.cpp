// The real anacald binary as a subprocess (TF Serving's pattern): port file, health, unix socket,
// TLS with bearer tokens, refused insecure remote listen, SIGTERM, bad PSF before listening.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <grpcpp/generic/generic_stub.h>

#include "anacal/core/sha256.h"
#include "anacal/v1/info.grpc.pb.h"
#include "anacal/v1/measure.grpc.pb.h"
#include "daemon_process.h"
#include "grpc/health/v1/health.grpc.pb.h"

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

fs::path make_temp_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("anacald_proc_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class Daemon : public anacal::testing::DaemonProcess {
 public:
  Daemon(const fs::path& dir, std::vector<std::string> args) : DaemonProcess(ANACALD_BINARY, dir, std::move(args)) {}
};

grpc::health::v1::HealthCheckResponse::ServingStatus health(const std::shared_ptr<grpc::Channel>& channel,
                                                            const std::string& service, grpc::Status* status_out = nullptr,
                                                            std::chrono::milliseconds timeout = 10s) {
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + timeout);
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service);
  grpc::health::v1::HealthCheckResponse resp;
  const grpc::Status s = stub->Check(&ctx, req, &resp);
  if (status_out) *status_out = s;
  return s.ok() ? resp.status() : grpc::health::v1::HealthCheckResponse::UNKNOWN;
}

grpc::Status server_info(const std::shared_ptr<grpc::Channel>& channel, anacal::v1::ServerInfo* info,
                         const std::string& token = "") {
  auto stub = anacal::v1::InfoService::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
  return stub->GetServerInfo(&ctx, {}, info);
}

// ServerReflection.ServerReflectionInfo with list_services (field 7 = ""), through the generic
// stub: the raw response bytes, in which the service names appear verbatim.
std::string reflection_list_services(const std::shared_ptr<grpc::Channel>& channel) {
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  auto call = stub.PrepareCall(&ctx, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  auto step = [&](auto&& start) {
    void* tag = nullptr;
    bool ok = false;
    start(reinterpret_cast<void*>(1));
    return cq.Next(&tag, &ok) && ok;
  };
  std::string out;
  if (!step([&](void* t) { call->StartCall(t); })) return out;
  const std::string request("\x3a\x00", 2);
  grpc::Slice slice(request);
  grpc::ByteBuffer buffer(&slice, 1);
  if (!step([&](void* t) { call->Write(buffer, t); })) return out;
  if (!step([&](void* t) { call->WritesDone(t); })) return out;
  grpc::ByteBuffer response;
  if (step([&](void* t) { call->Read(&response, t); })) {
    std::vector<grpc::Slice> slices;
    (void)response.Dump(&slices);
    for (const auto& sl : slices) out.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
  }
  grpc::Status status;
  step([&](void* t) { call->Finish(&status, t); });
  cq.Shutdown();
  void* tag;
  bool ok;
  while (cq.Next(&tag, &ok)) {
  }
  return out;
}

TEST(AnacaldProcess, ServesHealthAndInfoAndDrainsOnSigterm) {
  const fs::path dir = make_temp_dir("basic");
  const fs::path port_file = dir / "port";
  const fs::path sock = dir / "anacald.sock";
  Daemon d(dir, {"--listen", "127.0.0.1:0", "--listen", "unix:" + sock.string(), "--port-file", port_file.string(),
                 "--threads", "1", "--exit-timeout", "5", "--set", "snr_min=10", "--allowed-root", dir.string(),
                 "--spool-dir", (dir / "spool").string(), "--results-dir", (dir / "results").string()});
  const int port = d.wait_port(port_file);
  ASSERT_GT(port, 0) << d.log();
  EXPECT_TRUE(fs::is_directory(dir / "spool"));
  EXPECT_TRUE(fs::is_directory(dir / "results"));

  auto tcp = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  EXPECT_EQ(health(tcp, ""), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(health(tcp, "anacal.v1.InfoService"), grpc::health::v1::HealthCheckResponse::SERVING);
  // Every anacal.v1 service the binary registers is SERVING under its own name.
  for (const char* name : {"anacal.v1.MeasurementService", "anacal.v1.SimulationService", "anacal.v1.FitService",
                           "anacal.v1.JobService"}) {
    if (d.log().find(name) == std::string::npos) continue;  // not registered in this build
    EXPECT_EQ(health(tcp, name), grpc::health::v1::HealthCheckResponse::SERVING) << name;
  }
  grpc::Status unknown;
  health(tcp, "anacal.v1.NoSuchService", &unknown);
  EXPECT_EQ(unknown.error_code(), grpc::StatusCode::NOT_FOUND);

  anacal::v1::ServerInfo info;
  ASSERT_TRUE(server_info(tcp, &info).ok());
  EXPECT_EQ(info.api_version(), "anacal.v1");
  EXPECT_EQ(info.threads(), 1);
  EXPECT_EQ(info.config_sha256().size(), 64u);
  EXPECT_NE(info.psf_description().find("moffat"), std::string::npos);
  ASSERT_EQ(info.allowed_roots_size(), 1);
  EXPECT_EQ(info.limits().max_queued_jobs(), 64);
  // The effective limits: the per-client quota resolved (half of 8 GiB), the per-request memory
  // from the memory budget over the one worker slot.
  EXPECT_EQ(info.limits().max_spool_bytes_per_client(), 4LL << 30);
  EXPECT_GT(info.limits().max_request_bytes(), 0);
  EXPECT_NE(d.log().find("max_request_bytes " + std::to_string(info.limits().max_request_bytes())), std::string::npos)
      << d.log();

  // Reflection lists the API, health and itself.
  const std::string services = reflection_list_services(tcp);
  EXPECT_NE(services.find("anacal.v1.InfoService"), std::string::npos) << services;
  EXPECT_NE(services.find("grpc.health.v1.Health"), std::string::npos) << services;
  EXPECT_NE(services.find("grpc.reflection.v1alpha.ServerReflection"), std::string::npos) << services;

  // The same server over its unix socket.
  auto unix_channel = grpc::CreateChannel("unix:" + sock.string(), grpc::InsecureChannelCredentials());
  EXPECT_EQ(health(unix_channel, ""), grpc::health::v1::HealthCheckResponse::SERVING);
  anacal::v1::ServerInfo info2;
  ASSERT_TRUE(server_info(unix_channel, &info2).ok());
  EXPECT_EQ(info2.instance_id(), info.instance_id());
  EXPECT_GE(info2.requests_served(), 1);

  // SIGHUP does not stop the server.
  d.signal(SIGHUP);
  for (int i = 0; i < 200 && d.log().find("SIGHUP ignored") == std::string::npos; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(health(tcp, ""), grpc::health::v1::HealthCheckResponse::SERVING) << d.log();

  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(), 0) << d.log();
  EXPECT_FALSE(fs::exists(port_file));
  EXPECT_FALSE(fs::exists(sock));
  const std::string log = d.log();
  EXPECT_NE(log.find("SIGTERM received"), std::string::npos) << log;
  EXPECT_NE(log.find("request_id="), std::string::npos) << log;
  fs::remove_all(dir);
}

TEST(AnacaldProcess, HealthWatchSeesNotServingWhileDraining) {
  const fs::path dir = make_temp_dir("watch");
  const fs::path port_file = dir / "port";
  Daemon d(dir, {"--listen", "127.0.0.1:0", "--port-file", port_file.string(), "--exit-timeout", "0.5"});
  const int port = d.wait_port(port_file);
  ASSERT_GT(port, 0) << d.log();
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 20s);
  grpc::health::v1::HealthCheckRequest req;
  auto watch = stub->Watch(&ctx, req);
  grpc::health::v1::HealthCheckResponse resp;
  ASSERT_TRUE(watch->Read(&resp));
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  // The open watch is a call in flight: the drain waits for it up to the exit timeout, then stops it.
  d.signal(SIGTERM);
  ASSERT_TRUE(watch->Read(&resp));
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  while (watch->Read(&resp)) {
  }
  EXPECT_FALSE(watch->Finish().ok());
  EXPECT_EQ(d.wait_exit(), 0) << d.log();
  EXPECT_NE(d.log().find("exit timeout reached"), std::string::npos) << d.log();
  EXPECT_FALSE(fs::exists(port_file));
  fs::remove_all(dir);
}

TEST(AnacaldProcess, SecondSignalStopsTheDrainAtOnce) {
  const fs::path dir = make_temp_dir("second");
  const fs::path port_file = dir / "port";
  Daemon d(dir, {"--listen", "127.0.0.1:0", "--port-file", port_file.string(), "--exit-timeout", "600"});
  const int port = d.wait_port(port_file);
  ASSERT_GT(port, 0) << d.log();
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 20s);
  auto watch = stub->Watch(&ctx, grpc::health::v1::HealthCheckRequest());
  grpc::health::v1::HealthCheckResponse resp;
  ASSERT_TRUE(watch->Read(&resp));
  d.signal(SIGTERM);
  ASSERT_TRUE(watch->Read(&resp));  // NOT_SERVING: the drain has begun and waits for the watch
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(), 0) << d.log();  // well before the 600 s exit timeout
  // Protects: the log says what the second signal does (before: "stopping the running work
  // now", while the daemon cut the drain short, stopped calls and jobs and exited).
  EXPECT_NE(d.log().find("SIGTERM during the drain: drain cut short; the calls and jobs still running are told to "
                         "stop (UNAVAILABLE), calls still open after 0.5 s are cancelled, then anacald exits"),
            std::string::npos)
      << d.log();
  EXPECT_NE(d.log().find("second signal: stopping the 1 call(s)"), std::string::npos) << d.log();
  ctx.TryCancel();
  fs::remove_all(dir);
}

TEST(AnacaldProcess, SigintAlsoExitsZeroAndJsonLogs) {
  const fs::path dir = make_temp_dir("sigint");
  const fs::path port_file = dir / "port";
  // A directory name that is not UTF-8 goes into the start-up lines (configuration, SERVING).
  const fs::path odd_root = dir / "r\xe9sum\xff\x01";
  fs::create_directories(odd_root);
  Daemon d(dir, {"--listen", "127.0.0.1:0", "--port-file", port_file.string(), "--log-format", "json",
                 "--allowed-root", odd_root.string()});
  ASSERT_GT(d.wait_port(port_file), 0) << d.log();
  d.signal(SIGINT);
  EXPECT_EQ(d.wait_exit(), 0) << d.log();
  // Protects: every line is one JSON object that a strict parser (valid UTF-8, no raw control
  // characters) accepts.
  std::istringstream lines(d.log());
  std::string line;
  int n = 0;
  bool saw_root = false;
  while (std::getline(lines, line)) {
    ++n;
    nlohmann::json j;
    ASSERT_NO_THROW(j = nlohmann::json::parse(line)) << line;
    ASSERT_TRUE(j.is_object()) << line;
    saw_root = saw_root || j["msg"].get<std::string>().find("r\xef\xbf\xbdsum\xef\xbf\xbd\x01") != std::string::npos;
  }
  EXPECT_GT(n, 3);
  EXPECT_TRUE(saw_root) << d.log();
  fs::remove_all(dir);
}

TEST(AnacaldProcess, NonLoopbackWithoutTlsIsRefused) {
  const fs::path dir = make_temp_dir("remote");
  Daemon d(dir, {"--listen", "0.0.0.0:0", "--port-file", (dir / "port").string()});
  EXPECT_EQ(d.wait_exit(), 1) << d.log();
  EXPECT_NE(d.log().find("--allow-insecure-remote"), std::string::npos) << d.log();
  EXPECT_FALSE(fs::exists(dir / "port"));
  fs::remove_all(dir);
}

TEST(AnacaldProcess, TakenPortFailsAtStart) {
  const fs::path dir = make_temp_dir("taken");
  const fs::path port_file = dir / "port";
  Daemon first(dir, {"--listen", "127.0.0.1:0", "--port-file", port_file.string()});
  const int port = first.wait_port(port_file);
  ASSERT_GT(port, 0) << first.log();
  const fs::path second_dir = dir / "second";
  fs::create_directories(second_dir);
  Daemon second(second_dir, {"--listen", "127.0.0.1:" + std::to_string(port), "--port-file", (second_dir / "port").string()});
  EXPECT_EQ(second.wait_exit(), 1) << second.log();
  EXPECT_NE(second.log().find("cannot listen"), std::string::npos) << second.log();
  EXPECT_FALSE(fs::exists(second_dir / "port"));
  first.signal(SIGTERM);
  EXPECT_EQ(first.wait_exit(), 0) << first.log();
  fs::remove_all(dir);
}

TEST(AnacaldProcess, BadPsfFailsBeforeListening) {
  const fs::path dir = make_temp_dir("badpsf");
  const fs::path psf = dir / "psf.fits";
  std::ofstream(psf) << "this is not a FITS file\n";
  Daemon d(dir, {"--listen", "127.0.0.1:0", "--port-file", (dir / "port").string(), "--set",
                 "observation.psf.model=image", "--set", "observation.psf.file=" + psf.string()});
  const int code = d.wait_exit();
  EXPECT_NE(code, 0) << d.log();
  EXPECT_NE(code, -1);
  EXPECT_FALSE(fs::exists(dir / "port"));
  EXPECT_NE(d.log().find("psf.fits"), std::string::npos) << d.log();
  EXPECT_EQ(d.log().find("SERVING"), std::string::npos) << d.log();

  // A bad value of the estimator settings too, and a bad flag is a usage error (2).
  Daemon e(dir, {"--listen", "127.0.0.1:0", "--set", "observation.psf.fwhm=-1"});
  EXPECT_EQ(e.wait_exit(), 1) << e.log();
  EXPECT_NE(e.log().find("fwhm"), std::string::npos) << e.log();
  Daemon f(dir, {"--threads", "x"});
  EXPECT_EQ(f.wait_exit(), 2) << f.log();
  // Protects: far more worker slots than CPUs is refused at start (exit 2) naming value and cap.
  Daemon g(dir, {"--listen", "127.0.0.1:0", "--threads", "100000"});
  EXPECT_EQ(g.wait_exit(), 2) << g.log();
  EXPECT_NE(g.log().find("100000 is above the cap of"), std::string::npos) << g.log();
  fs::remove_all(dir);
}

// Protects: a daemon killed mid-upload left `.<id>.part` (and finished `<id>.fits`) files that no
// restart removed; the next start on the spool sweeps them and says so. A second daemon on the
// same spool directory is refused instead of sweeping the first one's live uploads.
TEST(AnacaldProcess, RestartRemovesTheSpoolLeftoversOfAKilledDaemon) {
  const fs::path dir = make_temp_dir("killed");
  const fs::path spool = dir / "spool";
  const fs::path port_file = dir / "port";
  const std::vector<std::string> args = {"--listen", "127.0.0.1:0", "--port-file", port_file.string(), "--spool-dir",
                                         spool.string()};
  {
    Daemon d(dir, args);
    const int port = d.wait_port(port_file);
    ASSERT_GT(port, 0) << d.log();
    auto stub = anacal::v1::MeasurementService::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
    grpc::ClientContext ctx;
    anacal::v1::UploadImageResponse response;
    auto writer = stub->UploadImage(&ctx, &response);
    anacal::v1::UploadImageRequest msg;
    msg.mutable_header()->set_file_name("big.fits");
    msg.mutable_header()->set_total_bytes(2880 * 1000);
    msg.mutable_header()->set_sha256(std::string(64, 'a'));
    ASSERT_TRUE(writer->Write(msg));
    anacal::v1::UploadImageRequest chunk;
    chunk.set_chunk(std::string("SIMPLE  =                    T") + std::string(2880 * 10 - 30, ' '));
    ASSERT_TRUE(writer->Write(chunk));
    const auto has_part = [&] {
      for (const auto& f : fs::directory_iterator(spool))
        if (f.path().extension() == ".part" && fs::file_size(f.path()) > 0) return true;
      return false;
    };
    for (int i = 0; i < 2000 && !has_part(); ++i) std::this_thread::sleep_for(10ms);
    ASSERT_TRUE(has_part());
    d.kill();  // SIGKILL mid-upload
    ctx.TryCancel();
  }
  std::ofstream(spool / "0123456789abcdef0123456789abcdef.fits") << std::string(2880, ' ');  // a finished upload
  std::ofstream(spool / "keep.txt") << "not the spool's";
  fs::remove(port_file);
  Daemon d(dir, args);
  ASSERT_GT(d.wait_port(port_file), 0) << d.log();
  EXPECT_NE(d.log().find("removed 2 leftover file(s)"), std::string::npos) << d.log();
  std::vector<std::string> left;
  for (const auto& f : fs::directory_iterator(spool)) left.push_back(f.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{".anacald-spool.lock", "keep.txt"}));

  const fs::path other = dir / "other";
  fs::create_directories(other);
  Daemon second(other, {"--listen", "127.0.0.1:0", "--spool-dir", spool.string()});
  EXPECT_EQ(second.wait_exit(), 1) << second.log();
  EXPECT_NE(second.log().find("in use by another anacald"), std::string::npos) << second.log();
  EXPECT_TRUE(fs::exists(spool / "keep.txt"));
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(), 0) << d.log();

  // The spool's lock is its own: one directory may be both spool and results directory.
  const fs::path both = dir / "both";
  Daemon shared(both, {"--listen", "127.0.0.1:0", "--port-file", (both / "port").string(), "--spool-dir", both.string(),
                       "--results-dir", both.string()});
  ASSERT_GT(shared.wait_port(both / "port"), 0) << shared.log();
  shared.signal(SIGTERM);
  EXPECT_EQ(shared.wait_exit(), 0) << shared.log();
  fs::remove_all(dir);
}

// One 2880-byte FITS block, uploaded with `token`.
grpc::Status upload_block(const std::shared_ptr<grpc::Channel>& channel, const std::string& token) {
  const std::string block = std::string("SIMPLE  =                    T") + std::string(2880 - 30, ' ');
  auto stub = anacal::v1::MeasurementService::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  ctx.AddMetadata("authorization", "Bearer " + token);
  anacal::v1::UploadImageResponse response;
  auto writer = stub->UploadImage(&ctx, &response);
  anacal::v1::UploadImageRequest msg;
  msg.mutable_header()->set_file_name("block.fits");
  msg.mutable_header()->set_total_bytes(2880);
  msg.mutable_header()->set_sha256(anacal::core::sha256_hex(block));
  writer->Write(msg);
  anacal::v1::UploadImageRequest chunk;
  chunk.set_chunk(block);
  writer->Write(chunk);
  writer->WritesDone();
  return writer->Finish();
}

TEST(AnacaldProcess, TokensOnPlaintextLoopbackAndUnixSocket) {
  const fs::path dir = make_temp_dir("localtok");
  const fs::path tokens = dir / "tokens";
  std::ofstream(tokens) << anacal::core::sha256_hex("right-token") << "\n" << anacal::core::sha256_hex("other-token") << "\n";
  ::chmod(tokens.c_str(), 0600);
  const fs::path port_file = dir / "port";
  const fs::path sock = dir / "a.sock";
  Daemon d(dir, {"--listen", "127.0.0.1:0", "--listen", "unix:" + sock.string(), "--port-file", port_file.string(),
                 "--token-file", tokens.string(), "--max-upload-bytes", "2880", "--max-spool-bytes", "8640",
                 "--max-spool-bytes-per-client", "2880"});
  const int port = d.wait_port(port_file);
  ASSERT_GT(port, 0) << d.log();
  for (const std::string& target : {"127.0.0.1:" + std::to_string(port), "unix:" + sock.string()}) {
    auto channel = grpc::CreateChannel(target, grpc::InsecureChannelCredentials());
    anacal::v1::ServerInfo info;
    EXPECT_EQ(server_info(channel, &info, "wrong-token").error_code(), grpc::StatusCode::UNAUTHENTICATED) << target;
    EXPECT_EQ(server_info(channel, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED) << target;
    const grpc::Status ok = server_info(channel, &info, "right-token");
    EXPECT_TRUE(ok.ok()) << target << ": " << ok.error_message();
    EXPECT_EQ(health(channel, ""), grpc::health::v1::HealthCheckResponse::SERVING) << target;
  }
  // With tokens the spool quota is per token, not per peer address: one block each.
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  EXPECT_TRUE(upload_block(channel, "right-token").ok());
  const grpc::Status over = upload_block(channel, "right-token");
  EXPECT_EQ(over.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(over.error_message().find("client token:" + anacal::core::sha256_hex("right-token").substr(0, 16)),
            std::string::npos)
      << over.error_message();
  EXPECT_NE(over.error_message().find("max_spool_bytes_per_client 2880"), std::string::npos) << over.error_message();
  const grpc::Status other = upload_block(channel, "other-token");
  EXPECT_TRUE(other.ok()) << other.error_message();  // same peer, another client
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(), 0) << d.log();

  // Tokens to a remote plaintext address are refused, even with --allow-insecure-remote.
  Daemon e(dir, {"--listen", "0.0.0.0:0", "--allow-insecure-remote", "--token-file", tokens.string()});
  EXPECT_EQ(e.wait_exit(), 1) << e.log();
  EXPECT_NE(e.log().find("need TLS"), std::string::npos) << e.log();
  fs::remove_all(dir);
}

bool have_openssl() { return std::system("openssl version > /dev/null 2>&1") == 0; }

TEST(AnacaldProcess, TlsWithBearerTokens) {
  if (!have_openssl()) GTEST_SKIP() << "openssl is not installed";
  const fs::path dir = make_temp_dir("tls");
  const std::string cmd = "cd " + dir.string() +
                          " && openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout key.pem -out cert.pem -days 1 "
                          "-subj /CN=localhost -addext subjectAltName=DNS:localhost,IP:127.0.0.1 > openssl.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "openssl.log");
  const fs::path tokens = dir / "tokens";
  std::ofstream(tokens) << anacal::core::sha256_hex("right-token") << "\n";
  ::chmod(tokens.c_str(), 0600);

  const fs::path port_file = dir / "port";
  Daemon d(dir, {"--listen", "127.0.0.1:0", "--port-file", port_file.string(), "--tls-cert", (dir / "cert.pem").string(),
                 "--tls-key", (dir / "key.pem").string(), "--token-file", tokens.string()});
  const int port = d.wait_port(port_file);
  ASSERT_GT(port, 0) << d.log();

  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = slurp(dir / "cert.pem");
  grpc::ChannelArguments args;
  args.SetSslTargetNameOverride("localhost");
  auto channel = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port), grpc::SslCredentials(ssl), args);

  anacal::v1::ServerInfo info;
  EXPECT_EQ(server_info(channel, &info, "wrong-token").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(server_info(channel, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  const grpc::Status ok = server_info(channel, &info, "right-token");
  EXPECT_TRUE(ok.ok()) << ok.error_message();
  EXPECT_EQ(info.api_version(), "anacal.v1");
  // Health probes need no token.
  EXPECT_EQ(health(channel, ""), grpc::health::v1::HealthCheckResponse::SERVING);
  // A plaintext client cannot talk to the TLS port.
  auto plain = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  grpc::Status plain_status;
  health(plain, "", &plain_status, 500ms);
  EXPECT_FALSE(plain_status.ok());

  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(), 0) << d.log();

  // Mutual TLS: the self-signed certificate is also the client CA; a client without a certificate
  // is refused, one presenting it gets through.
  const fs::path port_file2 = dir / "port2";
  Daemon m(dir, {"--listen", "127.0.0.1:0", "--port-file", port_file2.string(), "--tls-cert", (dir / "cert.pem").string(),
                 "--tls-key", (dir / "key.pem").string(), "--tls-client-ca", (dir / "cert.pem").string()});
  const int port2 = m.wait_port(port_file2);
  ASSERT_GT(port2, 0) << m.log();
  const std::string target2 = "127.0.0.1:" + std::to_string(port2);
  auto anonymous = grpc::CreateCustomChannel(target2, grpc::SslCredentials(ssl), args);
  grpc::Status anonymous_status;
  health(anonymous, "", &anonymous_status, 2s);
  EXPECT_FALSE(anonymous_status.ok());
  grpc::SslCredentialsOptions with_cert = ssl;
  with_cert.pem_private_key = slurp(dir / "key.pem");
  with_cert.pem_cert_chain = slurp(dir / "cert.pem");
  auto authenticated = grpc::CreateCustomChannel(target2, grpc::SslCredentials(with_cert), args);
  EXPECT_TRUE(server_info(authenticated, &info).ok());
  m.signal(SIGTERM);
  EXPECT_EQ(m.wait_exit(), 0) << m.log();

  // A token file others can read is refused at start.
  ::chmod(tokens.c_str(), 0644);
  Daemon e(dir, {"--listen", "127.0.0.1:0", "--tls-cert", (dir / "cert.pem").string(), "--tls-key",
                 (dir / "key.pem").string(), "--token-file", tokens.string()});
  EXPECT_EQ(e.wait_exit(), 1) << e.log();
  EXPECT_NE(e.log().find("chmod 600"), std::string::npos) << e.log();
  fs::remove_all(dir);
}

}  // namespace
