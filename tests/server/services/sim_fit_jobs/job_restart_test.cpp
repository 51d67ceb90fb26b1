// JobService across a restart on the same results directory (issue 12): finished jobs are served
// again with their files and request_id idempotency, expired ones are purged with their files,
// queued ones survive a drain and run after the restart, interrupted ones end FAILED, corrupt or
// foreign records are skipped with a warning, directories without a record go at their TTL, and
// one service owns a results directory. Before the journal every job was NOT_FOUND after a restart
// and its directory stayed for ever.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <fstream>
#include <future>
#include <map>
#include <sstream>
#include <thread>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "job_journal.h"
#include "job_test_support.h"

namespace anacal::server {
namespace {

using namespace anacal::server::testing;
using ::testing::_;
using ::testing::HasSubstr;

using JobRestartTest = JobServiceFixture;

// The job as WatchJob last saw it (a default Job with state UNSPECIFIED when nothing came).
v1::Job watch_to_end(v1::JobService::Stub& stub, const std::string& id, grpc::Status* status) {
  const auto seen = watch(stub, id, status);
  return seen.empty() ? v1::Job() : seen.back();
}

// Protects: a finished job, its result files and its request_id outlive the service.
TEST_F(JobRestartTest, AFinishedJobIsServedAfterARestartWithItsResultFiles) {
  start({});
  const v1::Job job = submit(tiny_simulation("kept"));
  grpc::Status st;
  const v1::Job done = watch_to_end(*stub, job.job_id(), &st);
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error().message();
  ASSERT_EQ(done.result_location_size(), 4);

  restart();
  const v1::Job again = get(job.job_id(), &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(again.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(again.finished_unix_s(), done.finished_unix_s());
  EXPECT_EQ(again.simulate_summary().sources(), 4);
  ASSERT_EQ(again.result_location_size(), 4);
  for (const auto& p : again.result_location()) EXPECT_TRUE(fs::exists(p)) << p;
  const auto jobs = list();
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].job_id(), job.job_id());
  // The same request_id is still the same job; a different request under it is still refused.
  EXPECT_EQ(submit(tiny_simulation("kept")).job_id(), job.job_id());
  submit(tiny_simulation("kept", /*seed=*/2), &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::ALREADY_EXISTS);
}

// Reads FetchJobResult to the end: file name -> bytes, checked against each last chunk's size and
// SHA-256.
std::map<std::string, std::string> fetch(v1::JobService::Stub& stub, const std::string& id, grpc::Status* status) {
  grpc::ClientContext ctx;
  v1::FetchJobResultRequest r;
  r.set_job_id(id);
  auto reader = stub.FetchJobResult(&ctx, r);
  std::map<std::string, std::string> files;
  v1::FileChunk c;
  while (reader->Read(&c)) {
    std::string& f = files[c.name()];
    EXPECT_EQ(c.offset(), static_cast<std::int64_t>(f.size()));
    f += c.data();
    if (c.last()) {
      EXPECT_EQ(c.total_bytes(), static_cast<std::int64_t>(f.size()));
      EXPECT_EQ(c.sha256(), core::sha256_hex(f));
    }
  }
  *status = reader->Finish();
  return files;
}

// Protects: FetchJobResult streams every result of a succeeded job byte for byte (also after a
// restart), refuses jobs that have not succeeded, and never streams a file that is neither in the
// job's own directory nor under the allowed roots, even if the journal names one.
TEST_F(JobRestartTest, FetchStreamsTheResultsAndOnlyFilesThePolicyAllows) {
  start({});
  const v1::Job job = submit(tiny_simulation("fetched"));
  grpc::Status st;
  const v1::Job done = watch_to_end(*stub, job.job_id(), &st);
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error().message();
  restart();
  const auto files = fetch(*stub, job.job_id(), &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(files.size(), 4u);
  for (const auto& p : done.result_location()) {
    const auto it = files.find(fs::path(p).filename().string());
    ASSERT_NE(it, files.end()) << p;
    EXPECT_EQ(it->second, read_file(p)) << p;
  }
  fetch(*stub, "job-nope", &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);

  // A record whose result points outside (an edited journal): refused, nothing of it sent.
  const fs::path secret = base / "secret.txt";
  std::ofstream(secret) << "not for clients\n";
  LoadedJournal journal = load_job_journal(env->results_dir);
  ASSERT_EQ(journal.jobs.size(), 1u);
  JobEntry entry = journal.jobs[0];
  entry.job.add_result_location(secret.string());
  server.reset();
  service.reset();
  write_job_entry(env->results_dir, entry);
  restart();
  const auto leaked = fetch(*stub, job.job_id(), &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::PERMISSION_DENIED) << st.error_message();
  for (const auto& [name, bytes] : leaked) EXPECT_EQ(bytes.find("not for clients"), std::string::npos) << name;

  // A job that did not succeed has nothing to fetch.
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillOnce(until_stopped);
  JobCores stopped;
  stopped.simulate = sim;
  restart(stopped);
  const v1::Job running = submit(tiny_simulation("running"));
  wait_state(running.job_id(), v1::JOB_STATE_RUNNING);
  fetch(*stub, running.job_id(), &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(), HasSubstr("only a succeeded job has results"));
}

// Protects: the TTL runs on the wall clock across restarts; an expired job goes with its files.
TEST_F(JobRestartTest, AnExpiredJobIsPurgedWithItsFilesAtStart) {
  start({});
  const v1::Job job = submit(tiny_simulation("old"));
  grpc::Status st;
  ASSERT_EQ(watch_to_end(*stub, job.job_id(), &st).state(), v1::JOB_STATE_SUCCEEDED);
  ASSERT_TRUE(fs::exists(env->results_dir / job.job_id() / "tiny.fits"));
  std::this_thread::sleep_for(std::chrono::milliseconds(5));  // finished well over the 1 ms TTL ago

  restart({}, /*ttl_s=*/1e-3);
  EXPECT_FALSE(fs::exists(env->results_dir / job.job_id())) << "the expired job's directory is still there";
  get(job.job_id(), &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(list().empty());
  // Its request_id is free again.
  EXPECT_NE(submit(tiny_simulation("old")).job_id(), job.job_id());
}

// Protects: while draining, a running job finishes, a queued one is not started and not
// cancelled, new jobs are UNAVAILABLE; after the restart the queued job runs.
TEST_F(JobRestartTest, AQueuedJobSurvivesTheDrainAndRunsAfterTheRestart) {
  std::promise<void> gate;
  std::shared_future<void> opened = gate.get_future().share();
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillOnce([opened](const pipeline::SimulationRequest& r) {
    opened.wait();
    return default_simulation_core()->simulate(r);
  });
  JobCores cores;
  cores.simulate = sim;
  start(cores, /*slots=*/1);
  const v1::Job running = submit(tiny_simulation("first"));
  ASSERT_EQ(wait_state(running.job_id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING);
  const v1::Job queued = submit(tiny_simulation("second", 2));
  EXPECT_EQ(queued.state(), v1::JOB_STATE_QUEUED);

  env->admission->begin_drain();  // SIGTERM
  grpc::Status st;
  submit(tiny_simulation("late"), &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
  gate.set_value();
  const v1::Job finished = wait_state(running.job_id(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(finished.state(), v1::JOB_STATE_SUCCEEDED) << finished.error().message();
  // The slot goes back just after the record is written: then the daemon's drain sees no busy slot.
  for (int i = 0; i < 1000 && env->admission->running() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(env->admission->running(), 0);
  EXPECT_EQ(get(queued.job_id()).state(), v1::JOB_STATE_QUEUED);

  restart();  // the daemon's exit, then a new start (default cores)
  EXPECT_EQ(get(running.job_id()).state(), v1::JOB_STATE_SUCCEEDED);
  const v1::Job after = watch_to_end(*stub, queued.job_id(), &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(after.state(), v1::JOB_STATE_SUCCEEDED) << after.error().message();
  EXPECT_TRUE(fs::exists(env->results_dir / queued.job_id() / "tiny.fits"));
  EXPECT_EQ(list().size(), 2u);
}

// Protects: a job stopped by the shutdown is journaled as such (CANCELLED, UNAVAILABLE), and a
// record left RUNNING by a crash becomes FAILED with a message saying so, not run again.
TEST_F(JobRestartTest, StoppedAndInterruptedJobsAreReportedAfterARestart) {
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillOnce(until_stopped);
  JobCores cores;
  cores.simulate = sim;
  start(cores, /*slots=*/1);
  const v1::Job stopped = submit(tiny_simulation("stopped"));
  ASSERT_EQ(wait_state(stopped.job_id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING);

  // A record as a killed daemon leaves it: RUNNING.
  JobEntry crashed;
  crashed.job.set_job_id("job-c0ffee-1");
  crashed.job.set_request_id("crashed");
  crashed.job.set_kind("simulate");
  crashed.job.set_state(v1::JOB_STATE_RUNNING);
  crashed.job.set_created_unix_s(1);
  crashed.job.set_started_unix_s(2);
  crashed.request = tiny_simulation("crashed");
  crashed.request.SerializeToString(&crashed.fingerprint);
  write_job_entry(env->results_dir, crashed);

  auto never = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*never, simulate(_)).Times(0);
  JobCores after;
  after.simulate = never;
  restart(after);
  const v1::Job a = get(stopped.job_id());
  EXPECT_EQ(a.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(a.error().code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_THAT(a.error().message(), HasSubstr("shut down"));
  const v1::Job b = get("job-c0ffee-1");
  EXPECT_EQ(b.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(b.error().code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_THAT(b.error().message(), HasSubstr("stopped while the job was running"));
  EXPECT_GT(b.finished_unix_s(), 0);
  // ... and its new state is on disk: the next start agrees.
  restart(after);
  EXPECT_EQ(get("job-c0ffee-1").state(), v1::JOB_STATE_FAILED);
}

// Protects: bad records never crash the start nor hide the good ones; they are named in a
// warning, their directories go at the TTL like any other without a record, and entries that are
// not job directories are never touched.
TEST_F(JobRestartTest, CorruptAndForeignRecordsAreSkippedWithAWarning) {
  start({});
  const v1::Job good = submit(tiny_simulation("good"));
  grpc::Status st;
  ASSERT_EQ(watch_to_end(*stub, good.job_id(), &st).state(), v1::JOB_STATE_SUCCEEDED);
  const fs::path results = env->results_dir;
  const std::string record = read_file(results / good.job_id() / kJobRecordName);
  ASSERT_FALSE(record.empty());
  const auto put = [&](const std::string& dir, const std::string& bytes) {
    fs::create_directories(results / dir);
    std::ofstream(results / dir / kJobRecordName, std::ios::binary) << bytes;
  };
  put("job-bad-1", "this is not a job record");
  put("job-bad-2", record.substr(0, record.size() / 2));                  // torn
  put("job-bad-3", record);                                               // someone else's record
  std::string flipped = record;
  flipped[flipped.size() / 2] ^= 0x10;
  put("job-bad-4", flipped);                                              // one bit flipped
  fs::create_directories(results / "job-bad-5");                          // no record at all
  fs::create_directories(results / "not-a-job");
  std::ofstream(results / "not-a-job" / "keep.txt") << "mine\n";

  std::ostringstream log_text;
  logger = std::make_shared<spdlog::logger>("jobs", std::make_shared<spdlog::sinks::ostream_sink_mt>(log_text));
  restart();
  const auto jobs = list();
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].job_id(), good.job_id());
  EXPECT_EQ(jobs[0].state(), v1::JOB_STATE_SUCCEEDED);
  logger->flush();
  const std::string warnings = log_text.str();
  for (const char* dir : {"job-bad-1", "job-bad-2", "job-bad-3", "job-bad-4"})
    EXPECT_THAT(warnings, HasSubstr(std::string(dir) + "/job.pb: skipped")) << warnings;
  for (const char* dir : {"job-bad-1", "job-bad-5"}) EXPECT_TRUE(fs::exists(results / dir)) << "removed before its TTL";

  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  restart({}, /*ttl_s=*/1e-3);
  for (const char* dir : {"job-bad-1", "job-bad-2", "job-bad-3", "job-bad-4", "job-bad-5"})
    EXPECT_FALSE(fs::exists(results / dir)) << dir << " (no record) outlived the TTL";
  EXPECT_FALSE(fs::exists(results / good.job_id()));
  EXPECT_TRUE(fs::exists(results / "not-a-job" / "keep.txt"));
}

// Protects: the record format rejects any single damaged byte (its SHA-256), never misreads it.
TEST(JobJournal, EveryDamagedByteIsDetected) {
  JobEntry e;
  e.job.set_job_id("job-1f-3");
  e.job.set_state(v1::JOB_STATE_SUCCEEDED);
  e.job.set_finished_unix_s(1.5e9);
  e.request = tiny_simulation("x");
  e.request.SerializeToString(&e.fingerprint);
  const std::string bytes = encode_job_entry(e);
  std::string why;
  const auto back = decode_job_entry(bytes, &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->job.job_id(), "job-1f-3");
  EXPECT_EQ(back->fingerprint, e.fingerprint);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string damaged = bytes;
    damaged[i] ^= 0x01;
    EXPECT_FALSE(decode_job_entry(damaged, &why)) << "byte " << i;
  }
  for (std::size_t n = 0; n < bytes.size(); ++n) EXPECT_FALSE(decode_job_entry(bytes.substr(0, n), &why)) << n;
  EXPECT_FALSE(decode_job_entry(bytes + "x", &why));
}

// Protects: two services (two daemons) never share one results directory's journal.
TEST_F(JobRestartTest, OneServicePerResultsDirectory) {
  start({});
  try {
    JobServiceImpl second(*env);
    FAIL() << "a second service started on " << env->results_dir;
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kFailedPrecondition);
    EXPECT_THAT(e.what(), HasSubstr("in use by another anacald"));
  }
}

}  // namespace
}  // namespace anacal::server
