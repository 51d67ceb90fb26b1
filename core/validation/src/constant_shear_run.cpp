// The in-process driver: resume stored groups, run the rest one per thread, store each as it ends.
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "anacal/core/error.h"
#include "anacal/core/threads.h"
#include "anacal/validation/constant_shear.h"

namespace anacal::validation {
namespace {

using core::ErrorCode;
using Clock = std::chrono::steady_clock;

void prepare_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    core::fail(ErrorCode::kPermissionDenied, dir + ": cannot create the results directory (" + ec.message() + ")");
}

}  // namespace

ConstantShearSummary run_constant_shear(const ConstantShearConfig& config, const RunOptions& options) {
  const auto t0 = Clock::now();
  const GroupRunner runner(config);
  const std::vector<EntryKey> keys = entries_of(config);
  const int n = config.groups;
  if (n < 2) core::fail(ErrorCode::kInvalidArgument, "constant shear: the jackknife needs --groups >= 2");
  const bool store = !options.results_dir.empty();
  if (store) prepare_dir(options.results_dir);

  // What each group still needs.
  std::vector<GroupResult> results(n);
  std::vector<std::vector<EntryKey>> missing(n);
  std::vector<int> todo;
  int resumed = 0;
  std::mutex mutex;
  int done = 0;
  auto report = [&](bool loaded) {
    std::lock_guard lock(mutex);
    ++done;
    if (options.progress) options.progress(done, n, loaded);
  };
  for (int g = 0; g < n; ++g) {
    std::optional<GroupResult> stored = store ? read_group_file(options.results_dir, g) : std::nullopt;
    if (stored && stored->fingerprint != runner.fingerprint())
      core::fail(ErrorCode::kFailedPrecondition,
                 options.results_dir + "/" + group_file_name(g) +
                     ": made with another configuration (seed, scene or estimator settings); use another --results-dir");
    if (stored) results[g] = std::move(*stored);
    results[g].group = g;
    results[g].fingerprint = runner.fingerprint();
    for (const EntryKey& k : keys)
      if (!results[g].find(k)) missing[g].push_back(k);
    if (missing[g].empty()) {
      ++resumed;
      report(true);
    } else {
      todo.push_back(g);
    }
  }

  const int threads = core::resolve_threads(options.threads);
  const int workers = std::max(1, std::min<int>(threads, static_cast<int>(todo.size())));
  const int inner = std::max(1, threads / workers);
  std::atomic<std::size_t> next{0};
  std::stop_source failed;
  std::stop_callback forward(options.stop, [&] { failed.request_stop(); });
  std::exception_ptr error;
  double group_seconds = 0;
  auto work = [&] {
    try {
      for (std::size_t i; (i = next.fetch_add(1)) < todo.size();) {
        if (failed.stop_requested()) break;
        const int g = todo[i];
        GroupResult fresh = runner.run(g, missing[g], inner, failed.get_token());
        GroupResult& r = results[g];
        for (EntrySums& e : fresh.entries) r.entries.push_back(std::move(e));
        r.seconds += fresh.seconds;
        if (store) write_group_file(options.results_dir, r);
        {
          std::lock_guard lock(mutex);
          group_seconds += fresh.seconds;
        }
        report(false);
      }
    } catch (...) {
      std::lock_guard lock(mutex);
      if (!error) error = std::current_exception();
      failed.request_stop();
    }
  };
  {
    std::vector<std::jthread> pool;
    for (int w = 1; w < workers; ++w) pool.emplace_back(work);
    work();
  }
  if (options.stop.stop_requested()) core::fail(ErrorCode::kCancelled, "constant-shear validation cancelled");
  if (error) std::rethrow_exception(error);

  ConstantShearSummary out = summarise(config, results);
  out.groups_resumed = resumed;
  out.groups_computed = static_cast<int>(todo.size());
  out.group_seconds = group_seconds;
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

}  // namespace anacal::validation
