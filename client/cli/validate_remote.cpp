#include "validate_remote.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "anacal/core/clock.h"
#include "anacal/v1/validate.grpc.pb.h"
#include "remote/remote.h"
#include "anacal/proto_convert/validation.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;
using Clock = std::chrono::steady_clock;

std::vector<std::string> split_servers(const std::string& list) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    std::size_t end = list.find(',', start);
    if (end == std::string::npos) end = list.size();
    std::string s = list.substr(start, end - start);
    s.erase(0, s.find_first_not_of(" \t"));
    s.erase(s.find_last_not_of(" \t") + 1);
    if (!s.empty()) out.push_back(s);
    start = end + 1;
  }
  return out;
}

bool retry_elsewhere(grpc::StatusCode code) {
  return code == grpc::StatusCode::UNAVAILABLE || code == grpc::StatusCode::DEADLINE_EXCEEDED;
}

// One unit's call on a stub; fills the response.
using UnitCall = std::function<grpc::Status(v1::ValidationService::Stub&, grpc::ClientContext&, std::size_t,
                                            v1::ValidationUnitResult&)>;
// Checks and stores a unit's result (throws core::Error).
using UnitStore = std::function<void(std::size_t, const v1::ValidationUnitResult&, const std::string& server)>;

RemoteRunReport run_units(const std::vector<std::string>& labels, const char* rpc, const RemoteTargets& targets,
                          const RemoteRunOptions& options, const UnitCall& call, const UnitStore& store) {
  const auto t0 = Clock::now();
  RemoteRunReport report;
  if (labels.empty()) return report;
  if (targets.servers.empty()) core::fail(ErrorCode::kInvalidArgument, "--server: no server given");
  const std::size_t n_servers = targets.servers.size();
  const int per_server = std::max(1, options.per_server);
  const int max_attempts = options.max_attempts > 0 ? options.max_attempts : static_cast<int>(2 * n_servers);
  const double deadline_s = targets.options.deadline_s > 0 ? targets.options.deadline_s : 6 * 3600.0;
  std::string token;
  if (targets.options.tls_ca.empty() && std::getenv("ANACAL_TLS_CA") == nullptr) token = remote::read_token(targets.options);

  std::vector<std::unique_ptr<v1::ValidationService::Stub>> stubs;
  for (const std::string& s : targets.servers) {
    remote::RemoteOptions o = targets.options;
    o.server = s;
    stubs.push_back(v1::ValidationService::NewStub(remote::make_channel(o)));
  }

  std::mutex mutex;
  std::condition_variable cv;
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < labels.size(); ++i) queue.push_back(i);
  std::vector<int> attempts(labels.size(), 0);
  std::vector<bool> dead(n_servers, false);
  std::set<grpc::ClientContext*> live;
  int in_flight = 0, done = 0;
  bool stopped = false;
  std::exception_ptr error;
  std::string last_unavailable;
  const int total = static_cast<int>(labels.size());
  const std::string mode = targets.options.progress;

  auto fail_run = [&](std::exception_ptr e) {  // under the lock
    if (!error) error = e;
    for (grpc::ClientContext* c : live) c->TryCancel();
  };

  auto worker = [&](std::size_t s) {
    const std::string& server = targets.servers[s];
    std::unique_lock lock(mutex);
    for (;;) {
      cv.wait(lock, [&] { return !queue.empty() || in_flight == 0 || error || stopped || dead[s]; });
      if (error || stopped || dead[s] || queue.empty()) return;
      const std::size_t u = queue.front();
      queue.pop_front();
      ++in_flight;
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() +
                           std::chrono::duration_cast<std::chrono::system_clock::duration>(
                               std::chrono::duration<double>(deadline_s)));
      if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
      live.insert(&context);
      lock.unlock();
      v1::ValidationUnitResult result;
      const grpc::Status status = call(*stubs[s], context, u, result);
      lock.lock();
      live.erase(&context);
      --in_flight;
      if (stopped || error) {
        cv.notify_all();
        return;
      }
      if (status.ok()) {
        lock.unlock();
        std::exception_ptr failed;
        try {
          store(u, result, server);
        } catch (...) {
          failed = std::current_exception();
        }
        lock.lock();
        if (failed) {
          fail_run(failed);
        } else {
          ++done;
          ++report.computed;
          if (options.progress) {
            options.progress(done, total, labels[u], server);
          } else if (mode == "json") {
            std::fprintf(stderr, "{\"event\":\"unit\",\"done\":%d,\"total\":%d,\"unit\":\"%s\",\"server\":\"%s\"}\n", done,
                         total, labels[u].c_str(), server.c_str());
          } else {
            std::fprintf(stderr, "anacal-cli: %d/%d %s done on %s\n", done, total, labels[u].c_str(), server.c_str());
          }
        }
      } else if (retry_elsewhere(status.error_code()) && ++attempts[u] < max_attempts) {
        // The server is gone or stuck: its units go to the others, it takes no more.
        queue.push_front(u);
        ++report.retried;
        if (!dead[s]) {
          dead[s] = true;
          report.dead_servers.push_back(server);
          std::fprintf(stderr, "anacal-cli: %s on %s failed (%s: %s); retrying its units on the other servers\n", rpc,
                       server.c_str(), remote::grpc_code_name(status.error_code()), status.error_message().c_str());
        }
        last_unavailable = server + ": " + remote::grpc_code_name(status.error_code()) + ": " + status.error_message();
      } else {
        std::string message = std::string(rpc) + " " + labels[u] + " on " + server + " failed: " +
                              remote::grpc_code_name(status.error_code());
        if (!status.error_message().empty()) message += ": " + status.error_message();
        fail_run(std::make_exception_ptr(remote::RemoteError(status.error_code(), message)));
      }
      cv.notify_all();
    }
  };

  {
    std::optional<remote::Call> sigint_guard;  // its SIGINT handler; its own context stays unused
    if (options.handle_sigint) sigint_guard.emplace(targets.options, std::chrono::hours(24 * 365));
    std::jthread watcher([&](std::stop_token quit) {
      while (!quit.stop_requested()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        if (!options.stop.stop_requested() && !(sigint_guard && sigint_guard->interrupted())) continue;
        std::lock_guard lock(mutex);
        stopped = true;
        for (grpc::ClientContext* c : live) c->TryCancel();
        cv.notify_all();
        return;
      }
    });
    std::vector<std::jthread> pool;
    for (std::size_t s = 0; s < n_servers; ++s)
      for (int k = 0; k < per_server; ++k) pool.emplace_back(worker, s);
    for (std::jthread& t : pool) t.join();
    watcher.request_stop();
  }
  report.seconds = core::seconds_since(t0);
  if (stopped) core::fail(ErrorCode::kCancelled, std::string(rpc) + ": interrupted; " + std::to_string(done) + " of " +
                                                     std::to_string(total) + " units stored (the rest resume next time)");
  if (error) std::rethrow_exception(error);
  if (done < total)
    throw remote::RemoteError(grpc::StatusCode::UNAVAILABLE,
                              std::string(rpc) + ": " + std::to_string(total - done) + " of " + std::to_string(total) +
                                  " units not run: no server left (last: " + last_unavailable +
                                  "); start anacald, name servers with --server, or run with --local");
  return report;
}

void check_fingerprint(const std::string& server, const std::string& theirs, const std::string& ours) {
  if (theirs != ours)
    core::fail(ErrorCode::kFailedPrecondition,
               server + " computed configuration fingerprint " + theirs + ", this client " + ours +
                   ": the server and the client are different versions (update one of them)");
}

}  // namespace

RemoteTargets remote_targets(const std::string& list, const remote::RemoteOptions& options) {
  RemoteTargets t;
  t.options = options;
  std::string given = list;
  if (given.empty()) given = options.server;
  if (given.empty())
    if (const char* env = std::getenv("ANACAL_SERVER")) given = env;
  if (given.empty()) given = remote::kDefaultTarget;
  t.servers = split_servers(given);
  return t;
}

RemoteRunReport run_constant_shear_groups_remote(const validation::ConstantShearConfig& config,
                                                 const std::vector<int>& groups, const RemoteTargets& targets,
                                                 const std::string& results_dir, const RemoteRunOptions& options) {
  validation::validate(config);
  std::filesystem::create_directories(results_dir);
  const std::string fingerprint = validation::fingerprint(config);
  v1::ConstantShearGroupRequest base;
  *base.mutable_config() = proto_convert::to_proto(config);
  base.set_threads(options.threads);
  std::vector<std::string> labels;
  for (int g : groups) labels.push_back("group " + std::to_string(g));
  return run_units(
      labels, "RunConstantShearGroup", targets, options,
      [&](v1::ValidationService::Stub& stub, grpc::ClientContext& context, std::size_t u, v1::ValidationUnitResult& out) {
        v1::ConstantShearGroupRequest request = base;
        request.set_group(groups[u]);
        return stub.RunConstantShearGroup(&context, request, &out);
      },
      [&](std::size_t u, const v1::ValidationUnitResult& out, const std::string& server) {
        check_fingerprint(server, out.fingerprint(), fingerprint);
        const validation::GroupResult r = validation::parse_group(out.result_text(), server + " " + labels[u]);
        if (r.group != groups[u] || r.fingerprint != fingerprint)
          core::fail(ErrorCode::kDataLoss, server + " answered " + labels[u] + " with another group or fingerprint");
        validation::write_group_file(results_dir, r);
      });
}

RemoteRunReport run_cluster_units_remote(const validation::ClusterValidationConfig& config,
                                         const std::vector<validation::ClusterUnit>& units,
                                         const RemoteTargets& targets, const std::string& results_dir,
                                         const RemoteRunOptions& options) {
  validation::validate_config(config);
  std::filesystem::create_directories(results_dir);
  const std::string fingerprint = validation::cluster_fingerprint(config);
  v1::ClusterRealisationRequest base;
  *base.mutable_config() = proto_convert::to_proto(config);
  base.set_threads(options.threads);
  std::vector<std::string> labels;
  for (const validation::ClusterUnit& u : units) {
    if (u.halo < 0 || static_cast<std::size_t>(u.halo) >= config.haloes.size())
      core::fail(ErrorCode::kInvalidArgument, "cluster unit: halo index " + std::to_string(u.halo) + " out of range");
    labels.push_back(validation::cluster_result_file_name(config.haloes[u.halo].m200c_msun, u.mode, u.realisation));
  }
  return run_units(
      labels, "RunClusterRealisation", targets, options,
      [&](v1::ValidationService::Stub& stub, grpc::ClientContext& context, std::size_t i, v1::ValidationUnitResult& out) {
        v1::ClusterRealisationRequest request = base;
        request.set_mass(config.haloes[units[i].halo].m200c_msun);
        request.set_mode(proto_convert::to_proto(units[i].mode));
        request.set_realisation(units[i].realisation);
        return stub.RunClusterRealisation(&context, request, &out);
      },
      [&](std::size_t i, const v1::ValidationUnitResult& out, const std::string& server) {
        check_fingerprint(server, out.fingerprint(), fingerprint);
        const validation::ClusterRealisationResult r =
            validation::parse_cluster_result(out.result_text(), config, server + " " + labels[i]);
        if (r.fingerprint != fingerprint || r.realisation != units[i].realisation || r.mode != units[i].mode ||
            r.mass != config.haloes[units[i].halo].m200c_msun)
          core::fail(ErrorCode::kDataLoss, server + " answered " + labels[i] + " with another unit or fingerprint");
        validation::write_cluster_result(results_dir, r);
      });
}

}  // namespace anacal::cli
