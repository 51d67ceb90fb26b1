#include "remote.h"

#include <CLI/CLI.hpp>
#include <grpcpp/security/credentials.h>
#include <signal.h>
#include <unistd.h>

#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "anacal/io/atomic_file.h"
#include "anacal/v1/common.pb.h"
#include "anacal/wire_limits.h"
#include "exit_codes.h"
#include "remote/number_rule.h"

namespace anacal::cli::remote {
namespace {

using core::ErrorCode;

std::string env_or(const char* name, const std::string& value) {
  if (!value.empty()) return value;
  const char* e = std::getenv(name);
  return e ? std::string(e) : std::string();
}

std::string read_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) core::fail(ErrorCode::kNotFound, std::string(what) + " " + path + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t at; (at = s.find(sep, start)) != std::string::npos; start = at + 1) parts.push_back(s.substr(start, at - start));
  parts.push_back(s.substr(start));
  return parts;
}

bool is_ipv4_host_port(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size()) return false;
  int dots = 0;
  for (std::size_t i = 0; i < colon; ++i) {
    if (s[i] == '.') ++dots;
    else if (s[i] < '0' || s[i] > '9') return false;
  }
  for (std::size_t i = colon + 1; i < s.size(); ++i)
    if (s[i] < '0' || s[i] > '9') return false;
  return dots == 3;
}

// Ctrl-C: the handler only sets a flag; the call's watcher thread does the cancelling.
std::atomic<bool> g_sigint{false};
extern "C" void on_sigint(int) { g_sigint.store(true); }

std::string format_seconds(double s) {
  char buf[32];
  if (s < 0) return "?";
  if (s < 100) std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 6000) std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  else std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s) / 3600, static_cast<int>(s) / 60 % 60);
  return buf;
}

}  // namespace

void add_remote_options(CLI::App& app, RemoteOptions& o) {
  app.add_option("--server", o.server,
                 "anacald address: HOST:PORT, unix:PATH or a comma-separated IPv4 list (round robin); "
                 "default $ANACAL_SERVER, else 127.0.0.1:50051")
      ->type_name("ADDR");
  app.add_option("--token-file", o.token_file, "File whose first line is the bearer token (default $ANACAL_TOKEN_FILE)")
      ->type_name("FILE");
  app.add_option("--tls-ca", o.tls_ca, "PEM CA certificate: connect with TLS (default $ANACAL_TLS_CA)")->type_name("FILE");
  app.add_option("--progress", o.progress, "Progress display: auto (bar on a terminal, else log lines), bar, log, json")
      ->check(CLI::IsMember({"auto", "bar", "log", "json"}));
  app.add_option("--deadline", o.deadline_s, "Per-call deadline in seconds (default: generous, per command)")
      ->check(number_rule("--deadline", config::NumberRule::kPositive))
      ->type_name("S");
}

bool server_named(const RemoteOptions& options) { return !env_or("ANACAL_SERVER", options.server).empty(); }

Target target(const RemoteOptions& options) {
  Target t;
  t.display = env_or("ANACAL_SERVER", options.server);
  if (t.display.empty()) t.display = kDefaultTarget;
  const std::string& s = t.display;
  if (s.find(',') != std::string::npos && s.find("://") == std::string::npos && s.rfind("ipv4:", 0) != 0 &&
      s.rfind("ipv6:", 0) != 0) {
    std::string list;
    for (const auto& part : split(s, ',')) {
      if (!is_ipv4_host_port(part))
        core::fail(ErrorCode::kInvalidArgument, "--server " + s + ": a list must be IPv4 HOST:PORT entries separated by commas ('" +
                                                    part + "' is not)");
      list += (list.empty() ? "" : ",") + part;
    }
    t.uri = "ipv4:" + list;
  } else {
    t.uri = s;
  }
  t.round_robin = t.uri.find(',') != std::string::npos || t.uri.rfind("dns:", 0) == 0;
  return t;
}

std::string read_token(const RemoteOptions& options) {
  const std::string path = env_or("ANACAL_TOKEN_FILE", options.token_file);
  if (path.empty()) return {};
  std::istringstream lines(read_file(path, "token file"));
  for (std::string line; std::getline(lines, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    std::size_t start = line.find_first_not_of(" \t");
    if (start != std::string::npos) return line.substr(start);
  }
  core::fail(ErrorCode::kInvalidArgument, "token file " + path + " is empty");
}

std::shared_ptr<grpc::Channel> make_channel(const RemoteOptions& options) {
  const Target t = target(options);
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(wire::kMaxMessageBytes);
  args.SetMaxSendMessageSize(wire::kMaxMessageBytes);
  // Long silent measurement streams must survive NATs and load balancers (docs/design/service.md §4).
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 60'000);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20'000);
  if (t.round_robin) args.SetLoadBalancingPolicyName("round_robin");
  std::shared_ptr<grpc::ChannelCredentials> creds;
  const std::string ca = env_or("ANACAL_TLS_CA", options.tls_ca);
  if (!ca.empty()) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = read_file(ca, "TLS CA certificate");
    creds = grpc::SslCredentials(ssl);
    const std::string token = read_token(options);
    if (!token.empty()) creds = grpc::CompositeChannelCredentials(creds, grpc::AccessTokenCredentials(token));
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  return grpc::CreateCustomChannel(t.uri, creds, args);
}

namespace {
// The ONE client code table: every gRPC status code, its name, and the core code closest to it
// (so code that only knows core::Error still sees the kind); exit_code_for() takes it from there.
struct GrpcCodeRow {
  grpc::StatusCode grpc;
  const char* name;
  ErrorCode core;
};
constexpr GrpcCodeRow kGrpcCodes[] = {
    {grpc::StatusCode::OK, "OK", ErrorCode::kOk},
    {grpc::StatusCode::CANCELLED, "CANCELLED", ErrorCode::kCancelled},
    {grpc::StatusCode::UNKNOWN, "UNKNOWN", ErrorCode::kInternal},
    {grpc::StatusCode::INVALID_ARGUMENT, "INVALID_ARGUMENT", ErrorCode::kInvalidArgument},
    {grpc::StatusCode::DEADLINE_EXCEEDED, "DEADLINE_EXCEEDED", ErrorCode::kDeadlineExceeded},
    {grpc::StatusCode::NOT_FOUND, "NOT_FOUND", ErrorCode::kNotFound},
    {grpc::StatusCode::ALREADY_EXISTS, "ALREADY_EXISTS", ErrorCode::kAlreadyExists},
    {grpc::StatusCode::PERMISSION_DENIED, "PERMISSION_DENIED", ErrorCode::kPermissionDenied},
    {grpc::StatusCode::RESOURCE_EXHAUSTED, "RESOURCE_EXHAUSTED", ErrorCode::kResourceExhausted},
    {grpc::StatusCode::FAILED_PRECONDITION, "FAILED_PRECONDITION", ErrorCode::kFailedPrecondition},
    {grpc::StatusCode::ABORTED, "ABORTED", ErrorCode::kInternal},
    {grpc::StatusCode::OUT_OF_RANGE, "OUT_OF_RANGE", ErrorCode::kInvalidArgument},
    {grpc::StatusCode::UNIMPLEMENTED, "UNIMPLEMENTED", ErrorCode::kUnimplemented},
    {grpc::StatusCode::INTERNAL, "INTERNAL", ErrorCode::kInternal},
    {grpc::StatusCode::UNAVAILABLE, "UNAVAILABLE", ErrorCode::kUnavailable},
    {grpc::StatusCode::DATA_LOSS, "DATA_LOSS", ErrorCode::kDataLoss},
    {grpc::StatusCode::UNAUTHENTICATED, "UNAUTHENTICATED", ErrorCode::kUnavailable},
};

// A code outside the table (a newer gRPC, or a number in a job record) reads as UNKNOWN.
const GrpcCodeRow& row_of(grpc::StatusCode code) {
  for (const auto& row : kGrpcCodes)
    if (row.grpc == code) return row;
  return kGrpcCodes[2];
}
}  // namespace

bool grpc_code_known(grpc::StatusCode code) {
  for (const auto& row : kGrpcCodes)
    if (row.grpc == code) return true;
  return false;
}
ErrorCode error_code_for_grpc(grpc::StatusCode code) { return row_of(code).core; }
int exit_code_for_grpc(grpc::StatusCode code) { return exit_code_for(error_code_for_grpc(code)); }
const char* grpc_code_name(grpc::StatusCode code) { return row_of(code).name; }

RemoteError::RemoteError(grpc::StatusCode grpc_code, const std::string& message)
    : core::Error(error_code_for_grpc(grpc_code), message), grpc_code_(grpc_code) {}

void check(const grpc::Status& status, const std::string& what, const RemoteOptions& options) {
  if (status.ok()) return;
  std::string message = what + " on " + target(options).display + " failed: " + grpc_code_name(status.error_code());
  if (!status.error_message().empty()) message += ": " + status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE)
    message += " (is anacald running there? see --server / ANACAL_SERVER)";
  throw RemoteError(status.error_code(), message);
}

struct Call::Watch {
  struct sigaction previous {};
  std::atomic<bool> interrupted{false};
  std::mutex mutex;
  std::condition_variable cv;
  bool done = false;
  std::thread thread;
};

Call::Call(const RemoteOptions& options, std::chrono::seconds default_deadline) : watch_(std::make_unique<Watch>()) {
  const double seconds = options.deadline_s > 0 ? options.deadline_s : static_cast<double>(default_deadline.count());
  context_.set_deadline(std::chrono::system_clock::now() +
                        std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::duration<double>(seconds)));
  // TLS channels carry the token as call credentials (make_channel); plaintext ones (loopback,
  // unix sockets) as metadata, since gRPC refuses call credentials on insecure channels.
  if (env_or("ANACAL_TLS_CA", options.tls_ca).empty()) {
    const std::string token = read_token(options);
    if (!token.empty()) context_.AddMetadata("authorization", "Bearer " + token);
  }
  g_sigint.store(false);
  struct sigaction sa {};
  sa.sa_handler = on_sigint;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &watch_->previous);
  Watch* w = watch_.get();
  w->thread = std::thread([this, w] {
    std::unique_lock lock(w->mutex);
    while (!w->done) {
      w->cv.wait_for(lock, std::chrono::milliseconds(50));
      if (w->done || !g_sigint.load()) continue;
      w->interrupted = true;
      context_.TryCancel();
      std::fputs("anacal-cli: interrupted; cancelling the call on the server (up to 5 s)\n", stderr);
      if (!w->cv.wait_for(lock, std::chrono::seconds(5), [w] { return w->done; })) {
        std::fputs("anacal-cli: the call did not end within 5 s after cancelling; exiting\n", stderr);
        io::remove_temp_outputs();  // _Exit runs no destructors: no half-written output may stay
        std::_Exit(kExitInterrupted);
      }
    }
  });
}

Call::~Call() {
  {
    std::lock_guard lock(watch_->mutex);
    watch_->done = true;
  }
  watch_->cv.notify_all();
  watch_->thread.join();
  sigaction(SIGINT, &watch_->previous, nullptr);
}

bool Call::interrupted() const { return watch_->interrupted.load(); }

ProgressDisplay::ProgressDisplay(const std::string& mode, bool quiet, std::chrono::seconds log_interval)
    : mode_(mode), quiet_(quiet), log_interval_(log_interval) {
  if (mode_ == "auto" || mode_.empty()) mode_ = isatty(STDERR_FILENO) ? "bar" : "log";
}

ProgressDisplay::~ProgressDisplay() { finish(); }

void ProgressDisplay::progress(const v1::Progress& p) {
  if (mode_ == "json") {
    nlohmann::ordered_json j;
    j["event"] = "progress";
    j["stage"] = p.stage();
    j["done"] = p.done();
    j["total"] = p.total();
    j["rows_emitted"] = p.rows_emitted();
    j["elapsed_s"] = p.elapsed_s();
    j["eta_s"] = p.eta_s();
    std::cerr << j.dump() << '\n' << std::flush;
    return;
  }
  if (quiet_) return;
  std::ostringstream line;
  line << p.stage();
  if (p.total() > 0) line << " " << p.done() << "/" << p.total();
  else if (p.done() > 0) line << " " << p.done();
  if (p.rows_emitted() > 0) line << ", " << p.rows_emitted() << " rows";
  line << ", " << format_seconds(p.elapsed_s());
  if (p.eta_s() >= 0) line << ", ETA " << format_seconds(p.eta_s());
  if (mode_ == "bar") {
    std::string bar;
    if (p.total() > 0) {
      const int width = 24;
      const int filled = static_cast<int>(width * std::min<double>(1.0, double(p.done()) / double(p.total())));
      bar = "[" + std::string(filled, '#') + std::string(width - filled, '.') + "] ";
    }
    std::string text = bar + line.str();
    if (text.size() < 78) text += std::string(78 - text.size(), ' ');
    std::cerr << '\r' << text << std::flush;
    bar_open_ = true;
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  if (p.stage() != last_stage_ || now - last_log_ >= log_interval_) {
    std::cerr << "progress: " << line.str() << '\n';
    last_stage_ = p.stage();
    last_log_ = now;
  }
}

void ProgressDisplay::log(const v1::LogRecord& record) {
  if (mode_ == "json") {
    nlohmann::ordered_json j;
    j["event"] = "log";
    j["level"] = record.level() == v1::LOG_LEVEL_WARNING ? "warning" : "info";
    j["message"] = record.message();
    std::cerr << j.dump() << '\n' << std::flush;
    return;
  }
  if (quiet_) return;
  finish();
  std::cerr << (record.level() == v1::LOG_LEVEL_WARNING ? "warning: " : "") << record.message() << '\n';
}

void ProgressDisplay::finish() {
  if (bar_open_) {
    std::cerr << '\n';
    bar_open_ = false;
  }
}

}  // namespace anacal::cli::remote
