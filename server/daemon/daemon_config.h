#pragma once
// The daemon's configuration (docs/design/service.md §7): built-in defaults < YAML file (--config) <
// ANACALD_* environment < command-line flags. Every key has one name in all three layers
// (flag --max-queued, YAML max_queued, environment ANACALD_MAX_QUEUED). Errors are
// kInvalidArgument and name the key and the layer it came from.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "server_limits.h"

namespace anacal::server {

// The limits' defaults are ServerLimits' (one definition); times in seconds.
inline constexpr ServerLimits kDefaultLimits{};

struct DaemonConfig {
  std::string config_file;  // --config: where the YAML layer came from ("" = none)
  std::vector<std::string> listen = {"127.0.0.1:50051"};
  std::string port_file;
  int threads = 0;  // 0 = CPUs of sched_getaffinity; at most max_threads()
  int max_queued = kDefaultLimits.max_queued_jobs;
  std::vector<std::string> allowed_roots;
  std::string spool_dir;    // "" = $TMPDIR/anacald-<pid>/spool
  std::string results_dir;  // "" = $TMPDIR/anacald-<pid>/results (kept at exit if it holds jobs)
  std::int64_t max_pixels = kDefaultLimits.max_pixels;
  std::int64_t max_upload_bytes = kDefaultLimits.max_upload_bytes;
  std::int64_t max_spool_bytes = kDefaultLimits.max_spool_bytes;
  std::int64_t max_spool_bytes_per_client = 0;  // 0 = max_spool_bytes / 2, at least max_upload_bytes
  std::int64_t max_message_bytes = kDefaultLimits.max_message_bytes;
  std::int64_t max_request_bytes = kDefaultLimits.max_request_bytes;  // 0 = physical memory / worker slots
  double upload_ttl = kDefaultLimits.upload_ttl_s;
  double stream_stall = kDefaultLimits.stream_stall_s;  // 0 = never
  double result_ttl = kDefaultLimits.result_ttl_s;
  double exit_timeout = kDefaultLimits.exit_timeout_s;
  std::string estimator_config;
  std::vector<std::string> set;  // KEY=VALUE estimator/observation overrides
  std::string tls_cert, tls_key, tls_client_ca;
  std::string token_file;
  bool allow_insecure_remote = false;
  std::string log_format = "plain";  // plain | json
  std::string log_level = "info";    // debug | info | warn | error

  // key -> where its value came from: "default", "config FILE", "environment ANACALD_X", "flag --x".
  std::map<std::string, std::string> origin;

  bool tls() const { return !tls_cert.empty(); }
  // max_spool_bytes_per_client with its default resolved.
  std::int64_t spool_bytes_per_client() const;
  ServerLimits limits() const;  // max_concurrent_jobs left 0: resolved from threads at start
};

// The result of parsing a command line: either a configuration to run, or something to print
// and an exit code (--help, --version, usage errors).
struct ParsedCommandLine {
  std::optional<DaemonConfig> config;
  std::string output;  // for --help / --version (stdout) or a usage error (stderr)
  int exit_code = 0;
};

// `environment` looks up a variable (nullopt = unset); the default reads the process environment.
using EnvironmentLookup = std::function<std::optional<std::string>(const std::string&)>;
EnvironmentLookup process_environment();

// Parses argv (argv[0] is the program name), layers YAML < environment < flags and validates.
// Bad values or unknown YAML keys give exit_code 2 and a message naming the key and its origin.
ParsedCommandLine parse_command_line(int argc, const char* const* argv,
                                     const EnvironmentLookup& environment = process_environment());

// The largest --threads: 4 x the CPUs the process may use (core::available_cpus()). More worker
// slots than that only add threads and shrink each request's memory budget.
int max_threads();

// Throws core::Error(kInvalidArgument) naming the key and its origin.
void validate(const DaemonConfig& config);

// The effective configuration as YAML, one key per line in flag order (comments carry the origin
// when `with_origin`). The SHA-256 is over the dump without origins: it identifies the values.
std::string dump_yaml(const DaemonConfig& config, bool with_origin = false);
std::string config_sha256(const DaemonConfig& config);

// "--version" text: product, git revision and the linked library versions.
std::string version_text();

// Listen addresses: "HOST:PORT", "[V6]:PORT" or "unix:/path". kInvalidArgument on anything else.
struct ListenAddress {
  std::string text;  // as given
  bool unix_socket = false;
  std::string host;  // TCP
  int port = 0;      // TCP; 0 = kernel-picked
  std::string path;  // unix
  bool loopback() const;  // unix sockets count as loopback (local only)
};
ListenAddress parse_listen_address(const std::string& text);

}  // namespace anacal::server
