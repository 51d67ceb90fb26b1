#pragma once
// The shared remote layer of anacal-cli: every command that calls anacald goes through it.
//   * target():         --server, else ANACAL_SERVER, else 127.0.0.1:50051. Accepts HOST:PORT,
//                       unix:PATH, and comma-separated IPv4 lists (a,b,c -> ipv4:a,b,c with
//                       round_robin load balancing); other gRPC URIs (dns:///, ipv4:) pass through.
//   * make_channel():   TLS (with --tls-ca) or plaintext; 8 MiB messages; keepalive.
//   * Call:             a ClientContext with a deadline and the bearer token, and Ctrl-C handling:
//                       SIGINT -> TryCancel(), then up to 5 s for the server to confirm, exit 130.
//   * check():          a non-OK grpc::Status -> RemoteError carrying the CLI exit code from
//                       exit_code_for_grpc(), the ONE gRPC-code -> ErrorCode -> exit-code table (docs/cli.md).
//   * ProgressDisplay:  renders anacal.v1 Progress/LogRecord events (bar on a TTY, timed log lines
//                       otherwise, or one JSON object per event).
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "anacal/core/error.h"
#include "remote_options.h"

namespace anacal::v1 {
class Progress;
class LogRecord;
}  // namespace anacal::v1

namespace CLI {
class App;
}

namespace anacal::cli::remote {

inline constexpr const char* kDefaultTarget = "127.0.0.1:50051";

// Registers --server, --token-file, --tls-ca, --progress and --deadline on the top-level app.
void add_remote_options(CLI::App& app, RemoteOptions& options);

// The gRPC target string; `round_robin` is set when it names several addresses.
struct Target {
  std::string uri;        // what grpc::CreateCustomChannel gets
  std::string display;    // what the user gave (for messages)
  bool round_robin = false;
};
Target target(const RemoteOptions& options);

std::shared_ptr<grpc::Channel> make_channel(const RemoteOptions& options);

// Whether a server was named (--server or $ANACAL_SERVER). The light commands (fit, covariance)
// run in this process unless one was: they take a second on a laptop, and a default address
// without a daemon there would only fail (docs/cli.md "Where commands run").
bool server_named(const RemoteOptions& options);

// The ONE client code table (docs/cli.md, "Exit codes"): gRPC code -> core ErrorCode
// (error_code_for_grpc) -> exit code (exit_code_for, exit_codes.h). So: OK 0; CANCELLED 130;
// INVALID_ARGUMENT, NOT_FOUND, PERMISSION_DENIED, FAILED_PRECONDITION, DATA_LOSS, OUT_OF_RANGE 3;
// UNAVAILABLE, UNAUTHENTICATED 4; RESOURCE_EXHAUSTED 5; ALREADY_EXISTS 2; DEADLINE_EXCEEDED,
// UNIMPLEMENTED, INTERNAL, UNKNOWN, ABORTED 1. Codes outside the table read as UNKNOWN.
core::ErrorCode error_code_for_grpc(grpc::StatusCode code);
int exit_code_for_grpc(grpc::StatusCode code);
const char* grpc_code_name(grpc::StatusCode code);
bool grpc_code_known(grpc::StatusCode code);  // whether the table has a row for `code`

// A failed call: the message names the call, the server and the gRPC code.
class RemoteError : public core::Error {
 public:
  RemoteError(grpc::StatusCode grpc_code, const std::string& message);
  grpc::StatusCode grpc_code() const noexcept { return grpc_code_; }
  int exit_code() const noexcept { return exit_code_for_grpc(grpc_code_); }

 private:
  grpc::StatusCode grpc_code_;
};

// Throws RemoteError unless `status` is OK. `what` names the call ("MeasureImage").
void check(const grpc::Status& status, const std::string& what, const RemoteOptions& options);

// One RPC's client context: deadline (options.deadline_s if set, else `default_deadline`), bearer
// token metadata on plaintext channels (call credentials on TLS ones), and while it lives a SIGINT
// handler that cancels this call. After a Ctrl-C, interrupted() is true and, if the call has not
// ended within 5 s, the process exits with 130.
class Call {
 public:
  Call(const RemoteOptions& options, std::chrono::seconds default_deadline);
  ~Call();
  Call(const Call&) = delete;
  Call& operator=(const Call&) = delete;

  grpc::ClientContext& context() { return context_; }
  grpc::ClientContext* operator->() { return &context_; }
  bool interrupted() const;

 private:
  grpc::ClientContext context_;
  struct Watch;
  std::unique_ptr<Watch> watch_;
};

// Renders progress on stderr. Modes: "bar" (one redrawn line), "log" (a line per stage and then
// at most every `log_interval`), "json" (one JSON object per event), "auto" (bar when stderr is a
// TTY, else log). `quiet` silences bar and log, never json.
class ProgressDisplay {
 public:
  ProgressDisplay(const std::string& mode, bool quiet, std::chrono::seconds log_interval = std::chrono::seconds(15));
  ~ProgressDisplay();
  void progress(const v1::Progress& p);
  void log(const v1::LogRecord& record);
  void finish();  // ends the bar line
  const std::string& mode() const { return mode_; }

 private:
  std::string mode_;
  bool quiet_;
  std::chrono::seconds log_interval_;
  std::chrono::steady_clock::time_point last_log_{};
  std::string last_stage_;
  bool bar_open_ = false;
};

// The bearer token (first non-empty line of the token file), or "" without one.
std::string read_token(const RemoteOptions& options);

}  // namespace anacal::cli::remote
