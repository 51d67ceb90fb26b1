#pragma once
// What every service handler gets from the daemon: limits, the default settings loaded at start,
// the path policy, spool and results directories, admission control and the shutdown token.
// Handlers hold a const reference; the daemon owns it and outlives the gRPC server.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "anacal/config/settings.h"
#include "admission.h"
#include "server_limits.h"
#include "path_policy.h"

namespace anacal::server {

struct ServiceEnv {
  ServerLimits limits;
  config::Settings default_settings;     // estimator + observation (PSF) defaults, validated at start
  std::string default_settings_sha256;
  std::string psf_description;           // the default PSF, as loaded
  PathPolicy paths;
  std::filesystem::path spool_dir;       // uploads (created by the daemon)
  std::filesystem::path results_dir;     // job results (created by the daemon)
  std::shared_ptr<Admission> admission;
  std::stop_token shutdown;              // trips at the drain deadline: running work must stop
  std::shared_ptr<spdlog::logger> logger;
  int cpus = 1;                          // sched_getaffinity
  // Filled by the daemon for GetServerInfo (defaults keep tests that build an env by hand valid).
  std::string config_sha256;             // the daemon's effective configuration
  std::vector<std::string> features;     // "upload", "server_path", "jobs", ... (set before serving)
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::shared_ptr<std::atomic<std::int64_t>> requests_served = std::make_shared<std::atomic<std::int64_t>>(0);
};

}  // namespace anacal::server
