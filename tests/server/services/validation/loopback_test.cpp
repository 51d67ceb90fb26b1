// The remote driver against two real anacald processes on 127.0.0.1:0, one killed mid-run: every
// unit completes on the survivor and the merged results equal a local run's exactly.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "anacal/core/error.h"
#include "daemon_process.h"
#include "remote/remote.h"
#include "tiny_configs.h"
#include "validate_remote.h"

namespace {

namespace fs = std::filesystem;
using namespace anacal;
using namespace std::chrono_literals;

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("anacal_valremote_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// One anacald on 127.0.0.1:<kernel port>, one worker thread.
class Daemon {
 public:
  explicit Daemon(const fs::path& dir)
      : process_(ANACALD_BINARY, dir,
                 {"--threads", "1", "--spool-dir", (dir / "spool").string(), "--results-dir", (dir / "results").string()}) {}
  std::string address() const { return process_.address(); }
  void kill() { process_.kill(); }

 private:
  anacal::testing::ListeningDaemon process_;
};

cli::RemoteTargets two_servers(Daemon& a, Daemon& b) {
  cli::remote::RemoteOptions o;
  o.progress = "log";
  return cli::remote_targets(a.address() + "," + b.address(), o);
}

TEST(ValidateRemote, ConstantShearSurvivesAKilledServer) {
  const fs::path dir = fresh_dir("shear");
  Daemon a(dir / "a"), b(dir / "b");
  const cli::RemoteTargets targets = two_servers(a, b);
  ASSERT_EQ(targets.servers.size(), 2u);
  const validation::ConstantShearConfig c = anacal::testing::tiny_constant_shear(6);
  std::vector<int> groups = {0, 1, 2, 3, 4, 5};
  cli::RemoteRunOptions o;
  o.handle_sigint = false;
  o.threads = 1;
  int seen = 0;
  o.progress = [&](int done, int total, const std::string&, const std::string&) {
    EXPECT_EQ(total, 6);
    seen = done;
    if (done == 1) b.kill();  // mid-run: b is computing (or about to ask for) a unit
  };
  const fs::path remote_dir = dir / "remote";
  const cli::RemoteRunReport report = cli::run_constant_shear_groups_remote(c, groups, targets, remote_dir.string(), o);
  EXPECT_EQ(report.computed, 6);
  EXPECT_EQ(seen, 6);
  ASSERT_EQ(report.dead_servers.size(), 1u);
  EXPECT_EQ(report.dead_servers[0], targets.servers[1]);
  EXPECT_GE(report.retried, 1);

  validation::RunOptions local;
  local.threads = 1;
  local.results_dir = (dir / "local").string();
  const validation::ConstantShearSummary mine = validation::run_constant_shear(c, local);
  // Resuming from the remote files computes nothing and gives the same numbers.
  validation::RunOptions resume;
  resume.threads = 1;
  resume.results_dir = remote_dir.string();
  const validation::ConstantShearSummary theirs = validation::run_constant_shear(c, resume);
  EXPECT_EQ(theirs.groups_resumed, 6);
  EXPECT_EQ(theirs.groups_computed, 0);
  ASSERT_EQ(theirs.entries.size(), mine.entries.size());
  for (std::size_t i = 0; i < mine.entries.size(); ++i) {
    EXPECT_EQ(theirs.entries[i].galaxies, mine.entries[i].galaxies);
    EXPECT_EQ(theirs.entries[i].forced.value.m, mine.entries[i].forced.value.m);
    EXPECT_EQ(theirs.entries[i].forced.value.c, mine.entries[i].forced.value.c);
    EXPECT_EQ(theirs.entries[i].detect.value.m, mine.entries[i].detect.value.m);
  }
  for (int g = 0; g < 6; ++g) {
    const auto x = validation::read_group_file(remote_dir.string(), g), y = validation::read_group_file(local.results_dir, g);
    ASSERT_TRUE(x && y);
    EXPECT_EQ(x->entries, y->entries);
  }
  fs::remove_all(dir);
}

TEST(ValidateRemote, ClusterSurvivesAKilledServer) {
  const fs::path dir = fresh_dir("cluster");
  Daemon a(dir / "a"), b(dir / "b");
  const cli::RemoteTargets targets = two_servers(a, b);
  const validation::ClusterValidationConfig c = anacal::testing::tiny_cluster(2);
  const std::vector<validation::ClusterUnit> units = validation::cluster_units(c);
  ASSERT_EQ(units.size(), 4u);
  cli::RemoteRunOptions o;
  o.handle_sigint = false;
  o.threads = 1;
  o.progress = [&](int done, int, const std::string&, const std::string&) {
    if (done == 1) a.kill();
  };
  const fs::path remote_dir = dir / "remote";
  const cli::RemoteRunReport report = cli::run_cluster_units_remote(c, units, targets, remote_dir.string(), o);
  EXPECT_EQ(report.computed, 4);
  ASSERT_EQ(report.dead_servers.size(), 1u);
  EXPECT_EQ(report.dead_servers[0], targets.servers[0]);

  validation::ClusterRunOptions local;
  local.threads = 1;
  local.results_dir = (dir / "local").string();
  validation::run_cluster_validation(c, local);
  const auto mine = validation::load_cluster_results(c, local.results_dir);
  const auto theirs = validation::load_cluster_results(c, remote_dir.string());
  ASSERT_EQ(theirs.size(), mine.size());
  for (std::size_t i = 0; i < mine.size(); ++i) EXPECT_EQ(theirs[i].members, mine[i].members);
  const validation::ClusterValidationSummary sm = validation::summarise_cluster_validation(c, mine);
  const validation::ClusterValidationSummary st = validation::summarise_cluster_validation(c, theirs);
  ASSERT_EQ(st.haloes.size(), sm.haloes.size());
  EXPECT_EQ(st.bias_a, sm.bias_a);
  EXPECT_EQ(st.bias_b, sm.bias_b);
  for (std::size_t h = 0; h < sm.haloes.size(); ++h) {
    ASSERT_EQ(st.haloes[h].profile.size(), sm.haloes[h].profile.size());
    for (std::size_t k = 0; k < sm.haloes[h].profile.size(); ++k) {
      EXPECT_EQ(st.haloes[h].profile[k].g_t, sm.haloes[h].profile[k].g_t);
      EXPECT_EQ(st.haloes[h].profile[k].g_t_err, sm.haloes[h].profile[k].g_t_err);
    }
  }
  fs::remove_all(dir);
}

TEST(ValidateRemote, NoServerLeftIsUnavailable) {
  const fs::path dir = fresh_dir("none");
  cli::remote::RemoteOptions ro;
  ro.deadline_s = 5;
  // A port nobody listens on (bound and closed by a daemon we kill at once).
  Daemon d(dir / "d");
  const std::string gone = d.address();
  d.kill();
  cli::RemoteRunOptions o;
  o.handle_sigint = false;
  try {
    cli::run_constant_shear_groups_remote(anacal::testing::tiny_constant_shear(2), {0, 1},
                                          cli::remote_targets(gone, ro), (dir / "r").string(), o);
    FAIL() << "expected UNAVAILABLE";
  } catch (const cli::remote::RemoteError& e) {
    EXPECT_EQ(e.grpc_code(), grpc::StatusCode::UNAVAILABLE);
    EXPECT_EQ(e.exit_code(), 4);
  }
  EXPECT_FALSE(fs::exists(dir / "r" / validation::group_file_name(0)));
  fs::remove_all(dir);
}

TEST(ValidateRemote, StopCancelsTheRun) {
  const fs::path dir = fresh_dir("stop");
  Daemon a(dir / "a");
  std::stop_source stop;
  stop.request_stop();
  cli::RemoteRunOptions o;
  o.handle_sigint = false;
  o.stop = stop.get_token();
  cli::remote::RemoteOptions ro;
  try {
    cli::run_constant_shear_groups_remote(anacal::testing::tiny_constant_shear(4), {0, 1, 2, 3},
                                          cli::remote_targets(a.address(), ro), (dir / "r").string(), o);
    FAIL() << "expected kCancelled";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kCancelled) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
