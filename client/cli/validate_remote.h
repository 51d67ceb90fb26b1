#pragma once
// Runs validation units (constant-shear groups, cluster realisations) on one or more anacald
// servers instead of the local loop of `anacal-cli validate ...`: one channel per server, a shared
// queue of units, `per_server` units in flight on each, each result checked (the server's
// configuration fingerprint must equal ours: else a version skew) and written atomically into the
// results directory by the core's own writer as it arrives, so resume and merge work as with
// --local. A unit whose server is UNAVAILABLE or past the deadline goes back to the queue for the
// other servers (that server takes no more work); any other error stops the run. Ctrl-C (and
// `stop`) cancels the calls in flight and ends with kCancelled.
#include <functional>
#include <stop_token>
#include <string>
#include <vector>

#include "anacal/validation/cluster_validation.h"
#include "anacal/validation/constant_shear.h"
#include "remote/remote_options.h"

namespace anacal::cli {

struct RemoteTargets {
  std::vector<std::string> servers;  // HOST:PORT or unix:PATH, one channel each
  remote::RemoteOptions options;     // token, TLS, deadline (per unit), progress mode
};

// "a:1,b:2" -> two servers (empty: options.server, else $ANACAL_SERVER, else the default target).
RemoteTargets remote_targets(const std::string& list, const remote::RemoteOptions& options);

struct RemoteRunOptions {
  int per_server = 1;    // units in flight per server
  int threads = 0;       // core threads per unit on the server (0 = the server's share)
  int max_attempts = 0;  // per unit (0 = 2 x servers)
  std::stop_token stop{};
  bool handle_sigint = true;  // Ctrl-C cancels (the remote layer's handler)
  // After each unit is stored: (done, total, unit label, server).
  std::function<void(int, int, const std::string&, const std::string&)> progress;
};

struct RemoteRunReport {
  int computed = 0, retried = 0;
  std::vector<std::string> dead_servers;
  double seconds = 0;
};

// Throws remote::RemoteError (the CLI exit code) for a failed run, core::Error kCancelled after a
// stop, kFailedPrecondition for a fingerprint mismatch.
RemoteRunReport run_constant_shear_groups_remote(const validation::ConstantShearConfig& config,
                                                 const std::vector<int>& groups, const RemoteTargets& targets,
                                                 const std::string& results_dir, const RemoteRunOptions& options = {});

RemoteRunReport run_cluster_units_remote(const validation::ClusterValidationConfig& config,
                                         const std::vector<validation::ClusterUnit>& units,
                                         const RemoteTargets& targets, const std::string& results_dir,
                                         const RemoteRunOptions& options = {});

}  // namespace anacal::cli
