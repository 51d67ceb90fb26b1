#include "daemon_config.h"

#include <google/protobuf/stubs/common.h>
#include <grpcpp/grpcpp.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/core/sha256.h"
#include "anacal/core/threads.h"
#include "anacal/core/version.h"
#include "anacal/io/fits_image.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using Values = std::vector<std::string>;

enum class Kind { kString, kList, kInt, kInt64, kBytes, kSeconds, kBool };

// One configuration key: the same name in YAML (max_queued), environment (ANACALD_MAX_QUEUED)
// and flags (--max-queued). Setters throw std::invalid_argument with the reason only; the caller
// adds the key and the origin.
struct Field {
  std::string key;
  Kind kind;
  std::string help;
  std::function<void(DaemonConfig&, const Values&)> set;
  std::function<Values(const DaemonConfig&)> get;
};

std::string flag_name(const std::string& key) {
  std::string f = key;
  std::replace(f.begin(), f.end(), '_', '-');
  return "--" + f;
}

std::string env_name(const std::string& key) {
  std::string e = "ANACALD_";
  for (char c : key) e += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return e;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::int64_t parse_int64(const std::string& text) {
  const std::string t = trim(text);
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec == std::errc() && ptr == t.data() + t.size() && !t.empty()) return v;
  // Also "1e8": integral values written in scientific notation.
  char* end = nullptr;
  const double d = std::strtod(t.c_str(), &end);
  if (!t.empty() && end == t.c_str() + t.size() && std::isfinite(d) && d == std::floor(d) &&
      std::fabs(d) < 9.2e18)
    return static_cast<std::int64_t>(d);
  throw std::invalid_argument("'" + text + "' is not an integer");
}

// "8388608", "8MiB", "2GiB", "1.5GB", "64K": binary multiples for K/M/G/KiB/MiB/GiB, decimal for kB/MB/GB.
std::int64_t parse_bytes(const std::string& text) {
  const std::string t = trim(text);
  std::size_t i = 0;
  while (i < t.size() && (std::isdigit(static_cast<unsigned char>(t[i])) || t[i] == '.' || t[i] == 'e' ||
                          t[i] == 'E' || t[i] == '+' || t[i] == '-'))
    ++i;
  // 'e' may start no suffix we know, so a number like "1e9" is read whole above.
  std::string number = t.substr(0, i), suffix = trim(t.substr(i));
  if (number.empty()) throw std::invalid_argument("'" + text + "' is not a byte count");
  static const std::map<std::string, double> factors = {
      {"", 1},        {"B", 1},           {"K", 1024.0},   {"KiB", 1024.0},   {"kB", 1e3},
      {"M", 1048576.0}, {"MiB", 1048576.0}, {"MB", 1e6},   {"G", 1073741824.0}, {"GiB", 1073741824.0},
      {"GB", 1e9},    {"T", 1099511627776.0}, {"TiB", 1099511627776.0}, {"TB", 1e12}};
  const auto f = factors.find(suffix);
  if (f == factors.end())
    throw std::invalid_argument("'" + text + "': unknown size suffix '" + suffix + "' (use KiB, MiB, GiB, kB, MB, GB)");
  char* end = nullptr;
  const double d = std::strtod(number.c_str(), &end);
  if (end != number.c_str() + number.size() || !std::isfinite(d))
    throw std::invalid_argument("'" + text + "' is not a byte count");
  const double bytes = d * f->second;
  if (bytes != std::floor(bytes) || std::fabs(bytes) > 9.2e18)
    throw std::invalid_argument("'" + text + "' is not a whole number of bytes");
  return static_cast<std::int64_t>(bytes);
}

// Seconds: "60", "2.5", "90s", "5m", "1h", "1d".
double parse_seconds(const std::string& text) {
  std::string t = trim(text);
  double factor = 1;
  if (!t.empty() && std::isalpha(static_cast<unsigned char>(t.back()))) {
    const char u = t.back();
    t.pop_back();
    if (u == 's') factor = 1;
    else if (u == 'm') factor = 60;
    else if (u == 'h') factor = 3600;
    else if (u == 'd') factor = 86400;
    else throw std::invalid_argument("'" + text + "': unknown time unit (use s, m, h or d)");
  }
  char* end = nullptr;
  const double d = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size() || !std::isfinite(d))
    throw std::invalid_argument("'" + text + "' is not a number of seconds");
  return d * factor;
}

bool parse_bool(const std::string& text) {
  std::string t = trim(text);
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  if (t == "1" || t == "true" || t == "yes" || t == "on") return true;
  if (t == "0" || t == "false" || t == "no" || t == "off" || t.empty()) return false;
  throw std::invalid_argument("'" + text + "' is not a boolean (true/false, 1/0, yes/no, on/off)");
}

const std::string& last(const Values& v) {
  if (v.empty()) throw std::invalid_argument("no value given");
  return v.back();
}

Field string_field(std::string key, std::string DaemonConfig::*member, std::string help) {
  return {key, Kind::kString, std::move(help), [member](DaemonConfig& c, const Values& v) { c.*member = last(v); },
          [member](const DaemonConfig& c) { return Values{c.*member}; }};
}
Field list_field(std::string key, std::vector<std::string> DaemonConfig::*member, std::string help) {
  return {key, Kind::kList, std::move(help), [member](DaemonConfig& c, const Values& v) { c.*member = v; },
          [member](const DaemonConfig& c) { return c.*member; }};
}
Field int_field(std::string key, int DaemonConfig::*member, std::string help) {
  return {key, Kind::kInt, std::move(help),
          [member](DaemonConfig& c, const Values& v) {
            const std::int64_t x = parse_int64(last(v));
            if (x < INT_MIN || x > INT_MAX) throw std::invalid_argument("'" + last(v) + "' is out of range");
            c.*member = static_cast<int>(x);
          },
          [member](const DaemonConfig& c) { return Values{std::to_string(c.*member)}; }};
}
Field int64_field(std::string key, std::int64_t DaemonConfig::*member, bool bytes, std::string help) {
  return {key, bytes ? Kind::kBytes : Kind::kInt64, std::move(help),
          [member, bytes](DaemonConfig& c, const Values& v) { c.*member = bytes ? parse_bytes(last(v)) : parse_int64(last(v)); },
          [member](const DaemonConfig& c) { return Values{std::to_string(c.*member)}; }};
}
Field seconds_field(std::string key, double DaemonConfig::*member, std::string help) {
  return {key, Kind::kSeconds, std::move(help),
          [member](DaemonConfig& c, const Values& v) { c.*member = parse_seconds(last(v)); },
          [member](const DaemonConfig& c) { return Values{core::format_significant(c.*member, 17)}; }};
}
Field bool_field(std::string key, bool DaemonConfig::*member, std::string help) {
  return {key, Kind::kBool, std::move(help), [member](DaemonConfig& c, const Values& v) { c.*member = parse_bool(last(v)); },
          [member](const DaemonConfig& c) { return Values{c.*member ? "true" : "false"}; }};
}

// In flag order; `config` itself is handled separately (it selects the YAML layer).
const std::vector<Field>& fields() {
  static const std::vector<Field> f = {
      list_field("listen", &DaemonConfig::listen,
                 "Listen address, repeatable: HOST:PORT (port 0 = kernel-picked) or unix:/path.sock"),
      string_field("port_file", &DaemonConfig::port_file,
                   "Once serving, write the bound port of the first TCP listener here (atomically)"),
      int_field("threads", &DaemonConfig::threads,
                "Worker slots and CPU budget (0 = the CPUs the process may use: affinity mask and CPU quota; at most 4 x those CPUs)"),
      int_field("max_queued", &DaemonConfig::max_queued, "Requests waiting for a worker; beyond: RESOURCE_EXHAUSTED"),
      list_field("allowed_root", &DaemonConfig::allowed_roots,
                 "Repeatable: server-side paths only below these directories (none = server paths refused)"),
      string_field("spool_dir", &DaemonConfig::spool_dir, "Upload spool (default $TMPDIR/anacald-<pid>/spool)"),
      string_field("results_dir", &DaemonConfig::results_dir, "Job results and their journal (default $TMPDIR/anacald-<pid>/results, kept at exit if it holds jobs)"),
      int64_field("max_pixels", &DaemonConfig::max_pixels, false, "Largest image (pixels) a request may use"),
      int64_field("max_upload_bytes", &DaemonConfig::max_upload_bytes, true, "Largest single upload (e.g. 2GiB)"),
      int64_field("max_spool_bytes", &DaemonConfig::max_spool_bytes, true, "All uploads held at once (e.g. 8GiB)"),
      int64_field("max_spool_bytes_per_client", &DaemonConfig::max_spool_bytes_per_client, true,
                  "Uploads one client (bearer token, else peer address) holds at once "
                  "(0 = max_spool_bytes / 2, at least max_upload_bytes)"),
      int64_field("max_message_bytes", &DaemonConfig::max_message_bytes, true, "gRPC receive and send message limit"),
      int64_field("max_request_bytes", &DaemonConfig::max_request_bytes, true,
                  "Largest estimated peak memory of one measurement (0 = memory / worker slots; memory = "
                  "physical memory or the cgroup's limit if lower)"),
      seconds_field("upload_ttl", &DaemonConfig::upload_ttl, "Seconds an unused upload is kept"),
      seconds_field("stream_stall", &DaemonConfig::stream_stall,
                    "Seconds a streamed reply may wait for a client that stopped reading before it is cancelled (0 = never)"),
      seconds_field("result_ttl", &DaemonConfig::result_ttl, "Seconds a finished job's results are kept"),
      seconds_field("exit_timeout", &DaemonConfig::exit_timeout, "Drain time after SIGTERM/SIGINT before work is stopped"),
      string_field("estimator_config", &DaemonConfig::estimator_config,
                   "YAML estimator/observation settings (the `anacal-cli config dump` format)"),
      list_field("set", &DaemonConfig::set, "Repeatable KEY=VALUE estimator/observation override (as anacal-cli --set)"),
      string_field("tls_cert", &DaemonConfig::tls_cert, "TLS certificate chain (PEM)"),
      string_field("tls_key", &DaemonConfig::tls_key, "TLS private key (PEM)"),
      string_field("tls_client_ca", &DaemonConfig::tls_client_ca, "CA bundle for client certificates: mutual TLS"),
      string_field("token_file", &DaemonConfig::token_file,
                   "Bearer tokens: one hex SHA-256 of a token per line (mode 0600; TLS unless loopback/unix)"),
      bool_field("allow_insecure_remote", &DaemonConfig::allow_insecure_remote,
                 "Permit plaintext on a non-loopback address"),
      string_field("log_format", &DaemonConfig::log_format, "plain or json"),
      string_field("log_level", &DaemonConfig::log_level, "debug, info, warn or error"),
  };
  return f;
}

const Field* find_field(const std::string& key) {
  for (const auto& f : fields())
    if (f.key == key) return &f;
  return nullptr;
}

[[noreturn]] void bad(const std::string& key, const std::string& origin, const std::string& why) {
  core::fail(ErrorCode::kInvalidArgument, key + " (" + origin + "): " + why);
}

void apply(DaemonConfig& c, const Field& f, const Values& v, const std::string& origin) {
  try {
    f.set(c, v);
  } catch (const std::invalid_argument& e) {
    bad(f.key, origin, e.what());
  }
  c.origin[f.key] = origin;
}

Values split_list(const std::string& text) {
  Values out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    item = trim(item);
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void apply_yaml(DaemonConfig& c, const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    core::fail(ErrorCode::kNotFound, "config " + path + ": cannot be read");
  } catch (const YAML::Exception& e) {
    core::fail(ErrorCode::kInvalidArgument, "config " + path + ": not valid YAML: " + e.what());
  }
  if (!root || root.IsNull()) return;
  if (!root.IsMap()) core::fail(ErrorCode::kInvalidArgument, "config " + path + ": must be a mapping of key: value");
  for (const auto& kv : root) {
    std::string key = kv.first.as<std::string>();
    std::replace(key.begin(), key.end(), '-', '_');
    const std::string origin = "config " + path + ":" + std::to_string(kv.first.Mark().line + 1);
    if (key == "allowed_roots") key = "allowed_root";  // the contract's plural spelling
    if (key == "config") bad(key, origin, "cannot be set inside the config file");
    const Field* f = find_field(key);
    if (!f) bad(key, origin, "unknown key (known: see anacald --help; names are the flags with '-' -> '_')");
    Values v;
    const YAML::Node& node = kv.second;
    if (node.IsSequence()) {
      if (f->kind != Kind::kList) bad(key, origin, "expects a single value, not a list");
      for (const auto& item : node) {
        if (!item.IsScalar()) bad(key, origin, "list items must be plain values");
        v.push_back(item.as<std::string>());
      }
    } else if (node.IsScalar()) {
      v.push_back(node.as<std::string>());
    } else if (node.IsNull()) {
      if (f->kind != Kind::kList && f->kind != Kind::kString) bad(key, origin, "has no value");
      if (f->kind == Kind::kString) v.push_back("");
    } else {
      bad(key, origin, "must be a value or a list of values, not a mapping");
    }
    apply(c, *f, v, origin);
  }
}

}  // namespace

EnvironmentLookup process_environment() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* v = std::getenv(name.c_str());
    if (!v) return std::nullopt;
    return std::string(v);
  };
}

ServerLimits DaemonConfig::limits() const {
  ServerLimits l;
  l.max_pixels = max_pixels;
  l.max_upload_bytes = max_upload_bytes;
  l.max_spool_bytes = max_spool_bytes;
  l.max_spool_bytes_per_client = spool_bytes_per_client();
  l.max_request_bytes = max_request_bytes;
  l.max_concurrent_jobs = threads;
  l.max_queued_jobs = max_queued;
  l.max_message_bytes = static_cast<int>(max_message_bytes);
  l.upload_ttl_s = upload_ttl;
  l.stream_stall_s = stream_stall;
  l.result_ttl_s = result_ttl;
  l.exit_timeout_s = exit_timeout;
  return l;
}

std::int64_t DaemonConfig::spool_bytes_per_client() const {
  if (max_spool_bytes_per_client > 0) return max_spool_bytes_per_client;
  return std::min(max_spool_bytes, std::max(max_spool_bytes / 2, max_upload_bytes));
}

int max_threads() { return 4 * std::max(1, core::available_cpus()); }

std::string version_text() {
  const int pv = GOOGLE_PROTOBUF_VERSION;
  std::ostringstream s;
  s << "anacald " << core::product_version() << " (git " << core::git_revision() << ")\n"
    << "api      anacal.v1\n"
    << "grpc     " << grpc::Version() << "\n"
    << "protobuf " << pv / 1000000 << "." << pv / 1000 % 1000 << "." << pv % 1000 << "\n"
    << "fftw     " << core::fftw_library_version() << "\n"
    << "cfitsio  " << io::cfitsio_version() << "\n";
  return s.str();
}

bool ListenAddress::loopback() const {
  if (unix_socket) return true;
  if (host == "localhost" || host == "::1" || host == "0:0:0:0:0:0:0:1") return true;
  return host.rfind("127.", 0) == 0;
}

ListenAddress parse_listen_address(const std::string& text) {
  ListenAddress a;
  a.text = text;
  if (text.rfind("unix:", 0) == 0) {
    a.unix_socket = true;
    a.path = text.substr(5);
    if (a.path.rfind("//", 0) == 0) a.path = a.path.substr(2);  // unix:///abs/path form
    if (a.path.empty()) core::fail(ErrorCode::kInvalidArgument, "listen address '" + text + "': unix: needs a path");
    return a;
  }
  std::string port;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':')
      core::fail(ErrorCode::kInvalidArgument, "listen address '" + text + "': expected [IPV6]:PORT");
    a.host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos || text.find(':') != colon)
      core::fail(ErrorCode::kInvalidArgument,
                 "listen address '" + text + "': expected HOST:PORT, [IPV6]:PORT or unix:/path.sock");
    a.host = text.substr(0, colon);
    port = text.substr(colon + 1);
  }
  int p = -1;
  const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), p);
  if (a.host.empty() || port.empty() || ec != std::errc() || ptr != port.data() + port.size() || p < 0 || p > 65535)
    core::fail(ErrorCode::kInvalidArgument, "listen address '" + text + "': needs a host and a port in [0, 65535]");
  a.port = p;
  return a;
}

void validate(const DaemonConfig& c) {
  auto origin = [&](const std::string& key) {
    const auto it = c.origin.find(key);
    return it == c.origin.end() ? std::string("default") : it->second;
  };
  auto check = [&](bool ok, const std::string& key, const std::string& why) {
    if (!ok) bad(key, origin(key), why);
  };
  check(!c.listen.empty(), "listen", "at least one listen address is needed");
  for (const auto& l : c.listen) {
    try {
      parse_listen_address(l);
    } catch (const core::Error& e) {
      bad("listen", origin("listen"), e.what());
    }
  }
  check(c.threads >= 0, "threads", "must be >= 0 (0 = all CPUs the process may use), got " + std::to_string(c.threads));
  check(c.threads <= max_threads(), "threads",
        std::to_string(c.threads) + " is above the cap of " + std::to_string(max_threads()) + " (4 x the " +
            std::to_string(core::available_cpus()) + " CPUs this process may use); give at most " +
            std::to_string(max_threads()) + ", or 0 for one slot per CPU");
  check(c.max_queued >= 0, "max_queued", "must be >= 0, got " + std::to_string(c.max_queued));
  check(c.max_pixels > 0, "max_pixels", "must be > 0");
  check(c.max_upload_bytes > 0, "max_upload_bytes", "must be > 0");
  check(c.max_spool_bytes >= c.max_upload_bytes, "max_spool_bytes", "must be >= max_upload_bytes");
  check(c.max_spool_bytes_per_client == 0 ||
            (c.max_spool_bytes_per_client >= c.max_upload_bytes && c.max_spool_bytes_per_client <= c.max_spool_bytes),
        "max_spool_bytes_per_client",
        "must be 0 (max_spool_bytes / 2) or within [max_upload_bytes " + std::to_string(c.max_upload_bytes) +
            ", max_spool_bytes " + std::to_string(c.max_spool_bytes) + "], got " +
            std::to_string(c.max_spool_bytes_per_client));
  check(c.max_request_bytes >= 0, "max_request_bytes", "must be >= 0 (0 = memory / worker slots)");
  // Chunks and batches are 1 MiB: the message limit must leave room for them.
  check(c.max_message_bytes >= (2 << 20) && c.max_message_bytes <= INT_MAX, "max_message_bytes",
        "must be in [2 MiB, 2 GiB), got " + std::to_string(c.max_message_bytes));
  check(c.upload_ttl > 0, "upload_ttl", "must be > 0 seconds");
  check(c.stream_stall >= 0, "stream_stall", "must be >= 0 seconds (0 = never)");
  check(c.result_ttl > 0, "result_ttl", "must be > 0 seconds");
  check(c.exit_timeout >= 0, "exit_timeout", "must be >= 0 seconds");
  check(c.log_format == "plain" || c.log_format == "json", "log_format", "must be plain or json, got '" + c.log_format + "'");
  check(c.log_level == "debug" || c.log_level == "info" || c.log_level == "warn" || c.log_level == "error",
        "log_level", "must be debug, info, warn or error, got '" + c.log_level + "'");
  check(c.tls_cert.empty() == c.tls_key.empty(), c.tls_cert.empty() ? "tls_key" : "tls_cert",
        "tls_cert and tls_key must be given together");
  check(c.tls_client_ca.empty() || c.tls(), "tls_client_ca", "mutual TLS needs tls_cert and tls_key as well");
  for (const auto& s : c.set)
    check(s.find('=') != std::string::npos && s.find('=') > 0, "set", "'" + s + "' is not KEY=VALUE");
}

std::string dump_yaml(const DaemonConfig& c, bool with_origin) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  auto emit = [&](const std::string& key, const Values& v, Kind kind) {
    out << YAML::Key << key << YAML::Value;
    if (kind == Kind::kList) {
      out << YAML::Flow << YAML::BeginSeq;
      for (const auto& item : v) out << item;
      out << YAML::EndSeq;
    } else if (kind == Kind::kString) {
      out << YAML::DoubleQuoted << v.front();
    } else {
      out << v.front();
    }
    if (with_origin) {
      const auto it = c.origin.find(key);
      out << YAML::Comment(it == c.origin.end() ? "default" : it->second);
    }
  };
  emit("config", Values{c.config_file}, Kind::kString);
  for (const auto& f : fields()) emit(f.key, f.get(c), f.kind);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string config_sha256(const DaemonConfig& c) { return core::sha256_hex(dump_yaml(c, false)); }

ParsedCommandLine parse_command_line(int argc, const char* const* argv, const EnvironmentLookup& environment) {
  ParsedCommandLine result;
  CLI::App app{"anacald: the AnaCal/FPFS weak-lensing measurement daemon (gRPC, anacal.v1).\n"
               "Every option is also a YAML key of --config (names with '-' -> '_') and an environment\n"
               "variable ANACALD_<NAME> (lists comma-separated); priority: YAML < environment < flags.",
               "anacald"};
  std::string config_file;
  bool version = false;
  std::map<std::string, Values> flag_values;
  std::map<std::string, bool> flag_bools;  // each boolean flag its own variable
  app.add_option("--config", config_file, "YAML daemon config (keys = flag names with '-' -> '_')");
  for (const auto& f : fields()) {
    if (f.kind == Kind::kBool) {
      app.add_flag(flag_name(f.key), flag_bools[f.key], f.help);
      continue;
    }
    auto* opt = app.add_option(flag_name(f.key), flag_values[f.key], f.help)->expected(1);
    if (f.kind == Kind::kList) opt->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    else opt->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    // --help: what each value is, and the built-in default (values are parsed as text by the
    // layered config, so CLI11 would call every one TEXT and show none).
    static const std::map<Kind, const char*> type_names = {{Kind::kString, "TEXT"},  {Kind::kList, "TEXT"},
                                                           {Kind::kInt, "INT"},      {Kind::kInt64, "INT"},
                                                           {Kind::kBytes, "BYTES"},  {Kind::kSeconds, "SECONDS"}};
    opt->type_name(f.key == "listen" ? "ADDR" : type_names.at(f.kind));
    const Values defaults = f.get(DaemonConfig{});
    std::string shown;
    for (const auto& v : defaults) shown += (shown.empty() ? "" : ",") + v;
    if (!shown.empty()) opt->default_str(shown);
  }
  app.add_flag("--version", version, "Print the version and the linked library versions, then exit");
  std::string footer = "Environment: ANACALD_CONFIG";
  for (const auto& f : fields()) footer += ", " + env_name(f.key);
  app.footer(footer + ".\nExit codes: 0 stopped cleanly, 1 start-up failed, 2 configuration error. See docs/anacald.md.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::ostringstream out, err;
    result.exit_code = app.exit(e, out, err);
    result.output = out.str() + err.str();
    if (result.exit_code != 0) result.exit_code = 2;
    return result;
  }
  if (version) {
    result.output = version_text();
    return result;
  }

  DaemonConfig c;
  try {
    // The YAML layer: --config, else ANACALD_CONFIG.
    std::string config_origin = "flag --config";
    if (config_file.empty()) {
      if (auto env = environment("ANACALD_CONFIG"); env && !env->empty()) {
        config_file = *env;
        config_origin = "environment ANACALD_CONFIG";
      }
    }
    if (!config_file.empty()) {
      c.config_file = config_file;
      c.origin["config"] = config_origin;
      apply_yaml(c, config_file);
    }
    for (const auto& f : fields()) {
      const std::string name = env_name(f.key);
      auto env = environment(name);
      if (!env && f.key == "allowed_root") {
        env = environment("ANACALD_ALLOWED_ROOTS");
        if (env) {
          apply(c, f, split_list(*env), "environment ANACALD_ALLOWED_ROOTS");
          continue;
        }
      }
      if (!env) continue;
      apply(c, f, f.kind == Kind::kList ? split_list(*env) : Values{*env}, "environment " + name);
    }
    for (const auto& f : fields()) {
      if (f.kind == Kind::kBool) {
        if (app.count(flag_name(f.key)) > 0) apply(c, f, Values{flag_bools[f.key] ? "true" : "false"}, "flag " + flag_name(f.key));
        continue;
      }
      if (app.count(flag_name(f.key)) == 0) continue;
      apply(c, f, flag_values[f.key], "flag " + flag_name(f.key));
    }
    validate(c);
  } catch (const core::Error& e) {
    result.output = std::string("anacald: configuration error: ") + e.what() + "\n";
    result.exit_code = 2;
    return result;
  }
  result.config = std::move(c);
  return result;
}

}  // namespace anacal::server
