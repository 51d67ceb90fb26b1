#include "daemon.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <spdlog/spdlog.h>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/core/threads.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/psf/psf_factory.h"
#include "auth.h"
#include "logging.h"
#include "memory_budget.h"
#include "request_log.h"
#include "services.h"

namespace anacal::server {
namespace fs = std::filesystem;
using core::ErrorCode;

namespace {

// The pixel scale the PSF is checked at when the settings leave it to each image's header.
constexpr double kCheckPixelScale = 0.2;

struct PreparedDefaults {
  config::Settings settings;
  std::string sha256;
  std::string psf_description;
};

// Settings and PSF are validated, and the PSF's Fourier data prepared, before any port opens:
// a bad PSF is a start-up failure, not an error on the first request.
PreparedDefaults prepare_defaults(const DaemonConfig& c, spdlog::logger& log) {
  config::ConfigBuilder builder;
  if (!c.estimator_config.empty()) builder.add_yaml_file(c.estimator_config);
  for (const auto& s : c.set) builder.add_override(s);
  PreparedDefaults d;
  d.settings = builder.build();
  d.sha256 = config::settings_sha256(d.settings);
  const auto& obs = d.settings.observation;
  const double scale = obs.pixel_scale.value_or(kCheckPixelScale);
  const psf::PsfProduct psf = psf::make_psf_image(obs.psf, d.settings.fpfs.npix, scale);
  fpfs::EstimatorOptions options;
  options.fpfs = d.settings.fpfs;
  options.psf = psf.psf.image;
  options.pixel_scale = scale;
  options.noise_variance = obs.noise_variance.value_or(1.0);
  options.mag_zero = obs.mag_zero;
  const fpfs::Estimator estimator(std::move(options));  // kernels, k_lim, deconvolution: throws on a bad PSF
  const auto& k = estimator.summary().kernel;
  d.psf_description = psf.description;
  if (!obs.pixel_scale) d.psf_description += " (pixel scale from each image's header; checked at 0.2)";
  log.info("PSF {} sha256={} prepared: kmax {} steps, klim {:.4g} rad/arcsec, {} k points, {:.1f} ms",
           psf.description, psf.sha256.substr(0, 16), k.kmax.steps, k.kmax.klim, k.num_k_points,
           estimator.summary().setup_seconds * 1e3);
  return d;
}

fs::path temp_root() {
  const char* t = std::getenv("TMPDIR");
  return fs::path(t && *t ? t : "/tmp");
}

void make_directory(const fs::path& dir, const char* key) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    core::fail(ErrorCode::kPermissionDenied, std::string(key) + " " + dir.string() + ": cannot be created (" +
                                                 (ec ? ec.message() : "not a directory") + ")");
  if (::access(dir.c_str(), W_OK) != 0)
    core::fail(ErrorCode::kPermissionDenied, std::string(key) + " " + dir.string() + ": not writable");
}

void write_port_file(const std::string& path, int port) {
  const std::string temp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(temp, std::ios::trunc);
    out << port << "\n";
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(temp, ec);
      core::fail(ErrorCode::kPermissionDenied, "port_file " + path + ": cannot be written");
    }
  }
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    core::fail(ErrorCode::kPermissionDenied, "port_file " + path + ": cannot be written (" + ec.message() + ")");
  }
}

// SIGTERM / SIGINT arrive here through sigtimedwait (not an async handler): the first starts the
// drain, a second one stops the running work at once.
class SignalWaiter {
 public:
  explicit SignalWaiter(std::stop_source force) : force_(std::move(force)) {
    thread_ = std::jthread([this](std::stop_token stop) { loop(stop); });
  }
  int wait_for_first() {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return signal_ != 0; });
    return signal_;
  }

 private:
  void loop(std::stop_token stop) {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGHUP);
    const timespec poll{0, 200'000'000};
    while (!stop.stop_requested()) {
      const int sig = ::sigtimedwait(&set, nullptr, &poll);
      if (sig <= 0) continue;
      if (sig == SIGHUP) {
        // Reload is left out of v1 (docs/design/service.md §7): it would have to swap settings atomically.
        spdlog::warn("SIGHUP ignored: configuration reload is not supported; restart anacald to apply changes");
        continue;
      }
      std::lock_guard lock(mutex_);
      const char* name = sig == SIGTERM ? "SIGTERM" : "SIGINT";
      if (signal_ == 0) {
        signal_ = sig;
        cv_.notify_all();
      } else if (!forced_) {
        // What the shutdown token does (run_daemon): the drain wait ends, the calls and jobs still
        // running are told to stop (they end UNAVAILABLE), open calls are cancelled after a 0.5 s
        // grace, then the daemon exits 0 as after a drain.
        forced_ = true;
        spdlog::warn("{} during the drain: drain cut short; the calls and jobs still running are told to stop "
                     "(UNAVAILABLE), calls still open after 0.5 s are cancelled, then anacald exits",
                     name);
        force_.request_stop();
      } else {
        spdlog::warn("{} again: already stopping; anacald exits once the stopped work has ended", name);
      }
    }
  }
  std::stop_source force_;
  std::mutex mutex_;
  std::condition_variable cv_;
  int signal_ = 0;
  bool forced_ = false;  // a second signal came
  std::jthread thread_;
};

// The default $TMPDIR/anacald-<pid> at exit: the spool goes; the results stay when a job is in
// them (its record and outputs: `--results-dir` that directory serves them again after a restart).
void remove_default_dirs(const fs::path& temp, spdlog::logger& log) {
  std::error_code ec;
  fs::remove_all(temp / "spool", ec);
  const fs::path results = temp / "results";
  bool jobs = false;
  for (fs::directory_iterator it(results, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().filename() != ".anacald.lock") jobs = true;
  if (jobs)
    log.info("job results kept in {}: start anacald with --results-dir {} to serve them again", results.string(),
             results.string());
  else
    fs::remove_all(temp, ec);
}

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

}  // namespace

void block_shutdown_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
}

int run_daemon(const DaemonConfig& c) {
  auto log = make_daemon_logger(c.log_format, c.log_level);
  const std::string config_sha = config_sha256(c);
  log->info("{} starting, pid {}", version_text().substr(0, version_text().find('\n')), ::getpid());
  {
    std::string dump = dump_yaml(c, /*with_origin=*/true);
    if (!dump.empty() && dump.back() == '\n') dump.pop_back();
    log->info("effective configuration (sha256 {}):\n{}", config_sha, dump);
  }

  ServiceEnv env;
  std::stop_source shutdown;
  std::vector<ListenAddress> addresses;
  fs::path owned_temp;  // the default $TMPDIR/anacald-<pid> (remove_default_dirs at exit)
  std::shared_ptr<grpc::ServerCredentials> tls, local_tcp, local_unix;
  try {
    for (const auto& l : c.listen) addresses.push_back(parse_listen_address(l));
    for (const auto& a : addresses)
      if (!a.loopback() && !c.tls() && !c.allow_insecure_remote)
        core::fail(ErrorCode::kInvalidArgument,
                   "listen " + a.text + ": a non-loopback address needs TLS (--tls-cert, --tls-key); "
                   "--allow-insecure-remote permits plaintext");

    const PreparedDefaults defaults = prepare_defaults(c, *log);
    log->info("estimator defaults: preset {}, settings sha256 {}", defaults.settings.fpfs.preset, defaults.sha256);

    const int threads = c.threads > 0 ? c.threads : core::available_cpus();
    env.limits = c.limits();
    env.limits.max_concurrent_jobs = threads;
    if (env.limits.max_request_bytes == 0) {
      // The cgroup's limit when lower: a container's OOM killer acts on it, not on physical RAM.
      const MemoryBudget memory = memory_budget(physical_memory_bytes());
      if (memory.bytes > 0) {
        env.limits.max_request_bytes = memory.bytes / threads;
        log->info("max_request_bytes {} = {} bytes ({}) / {} worker slots", env.limits.max_request_bytes, memory.bytes,
                  memory.source, threads);
      }
    }
    env.default_settings = defaults.settings;
    env.default_settings_sha256 = defaults.sha256;
    env.psf_description = defaults.psf_description;
    std::vector<fs::path> roots(c.allowed_roots.begin(), c.allowed_roots.end());
    env.paths = PathPolicy(roots);
    const fs::path temp = temp_root() / ("anacald-" + std::to_string(::getpid()));
    if (c.spool_dir.empty() || c.results_dir.empty()) owned_temp = temp;
    env.spool_dir = c.spool_dir.empty() ? temp / "spool" : fs::path(c.spool_dir);
    env.results_dir = c.results_dir.empty() ? temp / "results" : fs::path(c.results_dir);
    make_directory(env.spool_dir, "spool_dir");
    make_directory(env.results_dir, "results_dir");
    if (c.results_dir.empty()) log->info("job results in {} (default; kept at exit if it holds jobs)", env.results_dir.string());
    env.admission = std::make_shared<Admission>(threads, c.max_queued, threads);
    env.shutdown = shutdown.get_token();
    env.logger = log;
    env.cpus = threads;
    env.config_sha256 = config_sha;
    if (!c.port_file.empty()) {
      const fs::path parent = fs::absolute(c.port_file).parent_path();
      if (!fs::is_directory(parent))
        core::fail(ErrorCode::kNotFound, "port_file " + c.port_file + ": directory " + parent.string() + " does not exist");
    }

    std::shared_ptr<grpc::AuthMetadataProcessor> processor;
    if (!c.token_file.empty()) {
      for (const auto& a : addresses)
        if (!a.loopback() && !c.tls())
          core::fail(ErrorCode::kInvalidArgument, "token_file with listen " + a.text +
                                                      ": bearer tokens to a non-loopback address need TLS "
                                                      "(--tls-cert, --tls-key); they would travel in the clear");
      auto hashes = load_token_hashes(c.token_file);
      log->info("bearer tokens: {} accepted (token_file {})", hashes.size(), c.token_file);
      processor = std::make_shared<BearerTokenProcessor>(std::move(hashes));
    }
    if (c.tls()) {
      tls = make_tls_credentials({c.tls_cert, c.tls_key, c.tls_client_ca}, processor);
      log->info("TLS on every listener{}", c.tls_client_ca.empty() ? "" : ", client certificates required (mutual TLS)");
    } else if (processor) {
      // Plaintext on loopback or a unix socket with tokens: gRPC's local credentials accept plain
      // clients (no handshake on the wire) and, unlike insecure ones, run the token processor.
      local_tcp = grpc::experimental::LocalServerCredentials(LOCAL_TCP);
      local_tcp->SetAuthMetadataProcessor(processor);
      local_unix = grpc::experimental::LocalServerCredentials(UDS);
      local_unix->SetAuthMetadataProcessor(processor);
    }
  } catch (const core::Error& e) {
    log->error("start-up failed: {}", e.what());
    if (!owned_temp.empty()) {
      std::error_code ec;
      fs::remove_all(owned_temp, ec);
    }
    return kExitStartupFailed;
  }

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  std::vector<int> ports(addresses.size(), 0);
  for (std::size_t i = 0; i < addresses.size(); ++i) {
    const auto& a = addresses[i];
    std::shared_ptr<grpc::ServerCredentials> credentials =
        tls ? tls : a.unix_socket ? local_unix : local_tcp;
    if (!credentials) credentials = grpc::InsecureServerCredentials();
    builder.AddListeningPort(a.unix_socket ? "unix:" + a.path : a.text, credentials,
                             a.unix_socket ? nullptr : &ports[i]);
  }
  // Without SO_REUSEPORT a second daemon on a taken port fails at start instead of silently
  // sharing the port's connections with the first.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(env.limits.max_message_bytes);
  builder.SetMaxSendMessageSize(env.limits.max_message_bytes);
  // Long silent measurement streams must survive NATs and load balancers (docs/design/service.md §4).
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, 60'000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20'000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10'000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  auto in_flight = std::make_shared<std::atomic<int>>(0);
  interceptors.push_back(make_request_log_interceptor(log, env.requests_served, in_flight, !c.token_file.empty()));
  builder.experimental().SetInterceptorCreators(std::move(interceptors));

  std::vector<std::unique_ptr<grpc::Service>> services;
  try {
    register_services(builder, env, services);
  } catch (const core::Error& e) {
    log->error("start-up failed: a service could not be created: {}", e.what());
    return kExitStartupFailed;
  }
  env.features = service_features(services, env);
  const std::vector<std::string> names = service_names(services);

  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  bool bound = server != nullptr;
  for (std::size_t i = 0; i < addresses.size() && bound; ++i)
    if (!addresses[i].unix_socket && ports[i] == 0) bound = false;
  if (!bound) {
    log->error("start-up failed: cannot listen on {} (address in use, or not a local address?)", join(c.listen));
    if (server) server->Shutdown();
    services.clear();
    if (!owned_temp.empty()) {
      std::error_code ec;
      fs::remove_all(owned_temp, ec);
    }
    return kExitStartupFailed;
  }

  auto* health = server->GetHealthCheckService();
  health->SetServingStatus(true);  // "" and every registered name
  for (const auto& n : names) health->SetServingStatus(n, true);
  std::vector<std::string> where;
  int first_tcp_port = -1;
  for (std::size_t i = 0; i < addresses.size(); ++i) {
    if (addresses[i].unix_socket) {
      where.push_back("unix:" + addresses[i].path);
    } else {
      where.push_back(addresses[i].host + ":" + std::to_string(ports[i]));
      if (first_tcp_port < 0) first_tcp_port = ports[i];
    }
  }
  log->info("SERVING on {} ({}{}; {} worker slots, queue {}, {}; services {})", join(where),
            c.tls() ? "TLS" : "plaintext", c.token_file.empty() ? "" : " + bearer tokens", env.admission->slots(), env.admission->max_queued(),
            env.paths.enabled() ? "allowed roots " + join(c.allowed_roots) : "no server-side paths", join(names));
  bool port_file_written = false;
  if (!c.port_file.empty()) {
    if (first_tcp_port < 0) {
      log->warn("port_file {}: no TCP listener, nothing written", c.port_file);
    } else {
      try {
        write_port_file(c.port_file, first_tcp_port);
        port_file_written = true;
      } catch (const core::Error& e) {
        log->error("{}", e.what());
      }
    }
  }

  SignalWaiter signals(shutdown);
  const int sig = signals.wait_for_first();
  const auto drain = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(c.exit_timeout));
  log->info("{} received: NOT_SERVING, draining for up to {:.3g} s", sig == SIGTERM ? "SIGTERM" : "SIGINT", c.exit_timeout);
  health->SetServingStatus(false);
  env.admission->begin_drain();  // new work: UNAVAILABLE, so clients retry elsewhere
  // Wait for the calls in flight ourselves: grpc's Shutdown(deadline) would also wait for idle
  // client connections to go away, holding every exit for the whole timeout.
  const auto deadline = std::chrono::steady_clock::now() + drain;
  const auto stop_requested = shutdown.get_token();
  // Running jobs hold admission slots without a call in flight: the drain waits for them too
  // (queued jobs do not start; they stay in the jobs journal for the next start).
  const auto busy = [&] { return in_flight->load() > 0 || env.admission->running() > 0; };
  while (busy() && std::chrono::steady_clock::now() < deadline && !stop_requested.stop_requested())
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const int left = in_flight->load();
  const int slots_busy = env.admission->running();
  if (left > 0 || slots_busy > 0) {
    log->warn("{}: stopping the {} call(s) and {} busy worker slot(s) still running",
              stop_requested.stop_requested() ? "second signal" : "exit timeout reached", left, slots_busy);
    shutdown.request_stop();
  }
  // A short grace lets stopped handlers send their own status before the calls are cancelled.
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(left > 0 ? 500 : 0));
  shutdown.request_stop();  // jobs still queued or running in the services' own pools
  server->Wait();
  server.reset();
  services.clear();  // services join their own workers here
  std::error_code ec;
  if (port_file_written) fs::remove(c.port_file, ec);
  for (const auto& a : addresses)
    if (a.unix_socket && fs::is_socket(a.path, ec)) fs::remove(a.path, ec);
  if (!owned_temp.empty()) remove_default_dirs(owned_temp, *log);
  log->info("stopped; {} requests served", env.requests_served->load());
  log->flush();
  release_grpc_log();
  return kExitOk;
}

}  // namespace anacal::server
