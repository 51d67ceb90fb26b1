// The real anacald and its jobs across SIGTERM and a restart on the same --results-dir (issue 12):
// the drain lets a running job finish (it was cancelled at once before), a queued job stays in
// the journal and runs after the restart, a job cut off by SIGKILL is FAILED after the restart,
// and the default results directory is kept at exit when it holds jobs (it was deleted).
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <thread>

#include "anacal/v1/jobs.grpc.pb.h"
#include "daemon_process.h"
#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
namespace v1 = anacal::v1;

using anacal::testing::TempDir;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// A constant-shear field of side `size` pixels on a 4" grid, one thread.
v1::SubmitJobRequest simulation(const std::string& request_id, int size) {
  v1::SubmitJobRequest r;
  r.set_request_id(request_id);
  auto* s = r.mutable_simulate();
  s->set_output_stem("field");
  auto* f = s->mutable_field();
  f->set_size(size);
  f->set_seed(3);
  f->set_layout(v1::LAYOUT_GRID);
  f->set_spacing(4);
  f->set_population(v1::POPULATION_FIXED);
  f->set_noise_sigma(0.05);
  s->mutable_constant_shear()->set_g(0.02);
  s->set_threads(1);
  return r;
}

class Jobs {
 public:
  explicit Jobs(int port)
      : stub_(v1::JobService::NewStub(
            grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()))) {}
  grpc::Status submit(const v1::SubmitJobRequest& r, v1::Job* job) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    return stub_->SubmitJob(&ctx, r, job);
  }
  v1::Job get(const std::string& id, grpc::Status* status = nullptr) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    v1::GetJobRequest g;
    g.set_job_id(id);
    v1::Job job;
    const grpc::Status s = stub_->GetJob(&ctx, g, &job);
    if (status) *status = s;
    return job;
  }
  // Polls until the job is in `state` (or 20 s pass).
  v1::Job wait_state(const std::string& id, v1::JobState state) {
    v1::Job j;
    for (int i = 0; i < 2000; ++i) {
      j = get(id);
      if (j.state() == state) break;
      std::this_thread::sleep_for(10ms);
    }
    return j;
  }

 private:
  std::unique_ptr<v1::JobService::Stub> stub_;
};

using anacal::testing::ListeningDaemon;

std::vector<std::string> daemon_args(const fs::path& results, const std::string& exit_timeout = "60") {
  std::vector<std::string> a = {"--threads", "1", "--exit-timeout", exit_timeout};
  if (!results.empty()) {
    a.push_back("--results-dir");
    a.push_back(results.string());
  }
  return a;
}

// Protects: SIGTERM with a generous --exit-timeout lets the running job finish (before: cancelled
// at once), keeps the queued one QUEUED in the journal (before: cancelled), and a restart on the
// same results directory serves the first and runs the second (before: both NOT_FOUND).
TEST(AnacaldJobs, TheDrainLetsARunningJobFinishAndAQueuedJobRunsAfterTheRestart) {
  const TempDir tmp("anacald-jobs-drain");
  const fs::path& dir = tmp.path();
  const fs::path results = dir / "results";
  v1::Job running, queued;
  double sigterm_at = 0;
  {
    ListeningDaemon d(ANACALD_BINARY, dir / "first", daemon_args(results));
    const int port = d.port();
    ASSERT_GT(port, 0) << d.log();
    Jobs jobs(port);
    ASSERT_TRUE(jobs.submit(simulation("long", 1600), &running).ok());
    ASSERT_EQ(jobs.wait_state(running.job_id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING) << d.log();
    ASSERT_TRUE(jobs.submit(simulation("short", 64), &queued).ok());
    EXPECT_EQ(queued.state(), v1::JOB_STATE_QUEUED);
    sigterm_at = unix_now();
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait_exit(), 0) << d.log();
    EXPECT_NE(d.log().find("1 queued job(s) kept"), std::string::npos) << d.log();
  }
  ListeningDaemon e(ANACALD_BINARY, dir / "second", daemon_args(results));
  const int port = e.port();
  ASSERT_GT(port, 0) << e.log();
  Jobs jobs(port);
  grpc::Status st;
  const v1::Job finished = jobs.get(running.job_id(), &st);
  ASSERT_TRUE(st.ok()) << st.error_message() << "\n" << e.log();
  EXPECT_EQ(finished.state(), v1::JOB_STATE_SUCCEEDED) << finished.error().message();
  EXPECT_GT(finished.finished_unix_s(), sigterm_at) << "the job was not running at SIGTERM: make it longer";
  ASSERT_EQ(finished.result_location_size(), 1);
  EXPECT_TRUE(fs::exists(finished.result_location(0))) << finished.result_location(0);
  const v1::Job ran = jobs.wait_state(queued.job_id(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(ran.state(), v1::JOB_STATE_SUCCEEDED) << ran.error().message() << "\n" << e.log();
  EXPECT_GT(ran.started_unix_s(), sigterm_at);
  e.signal(SIGTERM);
  EXPECT_EQ(e.wait_exit(), 0) << e.log();
}

// Protects: a job still running at the exit timeout is stopped and journaled as stopped by the
// shutdown (CANCELLED, UNAVAILABLE), so the restart reports it (before: NOT_FOUND).
TEST(AnacaldJobs, AJobStoppedAtTheExitTimeoutIsReportedAfterTheRestart) {
  const TempDir tmp("anacald-jobs-timeout");
  const fs::path& dir = tmp.path();
  const fs::path results = dir / "results";
  v1::Job job;
  {
    // An exit timeout well under the job's run time.
    ListeningDaemon d(ANACALD_BINARY, dir / "first", daemon_args(results, "0.1"));
    const int port = d.port();
    ASSERT_GT(port, 0) << d.log();
    Jobs jobs(port);
    ASSERT_TRUE(jobs.submit(simulation("cut", 1600), &job).ok());
    ASSERT_EQ(jobs.wait_state(job.job_id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING) << d.log();
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait_exit(), 0) << d.log();
    EXPECT_NE(d.log().find("exit timeout reached"), std::string::npos) << d.log();
  }
  ListeningDaemon e(ANACALD_BINARY, dir / "second", daemon_args(results));
  const int port = e.port();
  ASSERT_GT(port, 0) << e.log();
  grpc::Status st;
  const v1::Job after = Jobs(port).get(job.job_id(), &st);
  ASSERT_TRUE(st.ok()) << st.error_message() << "\n" << e.log();
  EXPECT_EQ(after.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(after.error().code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_NE(after.error().message().find("shut down"), std::string::npos) << after.error().message();
  e.signal(SIGTERM);
  EXPECT_EQ(e.wait_exit(), 0) << e.log();
}

// Protects: a job cut off by SIGKILL is FAILED after the restart, saying why, and the killed
// daemon's lock on the results directory does not block the new one (before: NOT_FOUND).
TEST(AnacaldJobs, AJobRunningWhenTheDaemonIsKilledIsFailedAfterTheRestart) {
  const TempDir tmp("anacald-jobs-killed");
  const fs::path& dir = tmp.path();
  const fs::path results = dir / "results";
  v1::Job job;
  {
    ListeningDaemon d(ANACALD_BINARY, dir / "first", daemon_args(results));
    const int port = d.port();
    ASSERT_GT(port, 0) << d.log();
    Jobs jobs(port);
    ASSERT_TRUE(jobs.submit(simulation("killed", 1600), &job).ok());
    ASSERT_EQ(jobs.wait_state(job.job_id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING) << d.log();
    d.kill();
  }
  ListeningDaemon e(ANACALD_BINARY, dir / "second", daemon_args(results));
  const int port = e.port();
  ASSERT_GT(port, 0) << e.log();
  grpc::Status st;
  const v1::Job after = Jobs(port).get(job.job_id(), &st);
  ASSERT_TRUE(st.ok()) << st.error_message() << "\n" << e.log();
  EXPECT_EQ(after.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(after.error().code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_NE(after.error().message().find("stopped while the job was running"), std::string::npos) << after.error().message();
  EXPECT_NE(e.log().find("1 interrupted"), std::string::npos) << e.log();
  e.signal(SIGTERM);
  EXPECT_EQ(e.wait_exit(), 0) << e.log();
}

// Protects: without --results-dir the job results stay after exit (before: deleted with the
// daemon's temporary directory), at the path the log names, and serve a restart pointed there.
TEST(AnacaldJobs, TheDefaultResultsDirectoryIsKeptWhenItHoldsJobs) {
  const TempDir tmp("anacald-jobs-default");
  const fs::path& dir = tmp.path();
  v1::Job job;
  std::string log;
  {
    ListeningDaemon d(ANACALD_BINARY, dir / "first", daemon_args({}));
    const int port = d.port();
    ASSERT_GT(port, 0) << d.log();
    Jobs jobs(port);
    ASSERT_TRUE(jobs.submit(simulation("small", 64), &job).ok());
    ASSERT_EQ(jobs.wait_state(job.job_id(), v1::JOB_STATE_SUCCEEDED).state(), v1::JOB_STATE_SUCCEEDED) << d.log();
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait_exit(), 0) << d.log();
    log = d.log();
  }
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex("job results kept in (\\S+):"))) << log;
  const fs::path results = m[1].str();
  EXPECT_TRUE(fs::exists(results / job.job_id() / "field.fits")) << log;
  EXPECT_FALSE(fs::exists(results.parent_path() / "spool"));

  ListeningDaemon e(ANACALD_BINARY, dir / "second", daemon_args(results));
  const int port = e.port();
  ASSERT_GT(port, 0) << e.log();
  EXPECT_EQ(Jobs(port).get(job.job_id()).state(), v1::JOB_STATE_SUCCEEDED) << e.log();
  e.signal(SIGTERM);
  EXPECT_EQ(e.wait_exit(), 0) << e.log();
  fs::remove_all(results.parent_path());
}

}  // namespace
