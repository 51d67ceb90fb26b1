// JobService: life cycle (submit, watch to SUCCEEDED, result files), cancellation of a running
// job, idempotent submission, unknown ids, the bounded queue and shutdown; real simulation and
// measurement jobs over loopback.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "anacal/core/error.h"
#include "anacal/io/table.h"
#include "job_test_support.h"

namespace anacal::server {
namespace {

using namespace anacal::server::testing;
using ::testing::_;

using JobServiceTest = JobServiceFixture;

TEST_F(JobServiceTest, SimulationJobRunsToSucceededWithItsFilesInTheResultsDirectory) {
  start({});
  const v1::Job job = submit(tiny_simulation("sim-a"));
  EXPECT_EQ(job.kind(), "simulate");
  EXPECT_FALSE(job.job_id().empty());
  grpc::Status st;
  const auto seen = watch(*stub, job.job_id(), &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_FALSE(seen.empty());
  const v1::Job& last = seen.back();
  EXPECT_EQ(last.state(), v1::JOB_STATE_SUCCEEDED) << last.error().message();
  ASSERT_EQ(last.result_location_size(), 4);
  for (const auto& p : last.result_location()) {
    EXPECT_TRUE(fs::exists(p)) << p;
    EXPECT_EQ(fs::path(p).parent_path(), env->results_dir / job.job_id());
  }
  EXPECT_EQ(fs::path(last.result_location(0)).filename(), "tiny.fits");
  EXPECT_EQ(last.simulate_summary().sources(), 4);  // a 2 x 2 grid (96 px, 8" spacing)
  EXPECT_GT(last.finished_unix_s(), 0);
  EXPECT_GE(last.finished_unix_s(), last.started_unix_s());
  // Watching a finished job gives its final state at once.
  const auto again = watch(*stub, job.job_id(), &st);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].state(), v1::JOB_STATE_SUCCEEDED);
}

TEST_F(JobServiceTest, CancellingARunningJobStopsTheCoreAndEndsCancelled) {
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillOnce(until_stopped);
  JobCores cores;
  cores.simulate = sim;
  start(cores);
  const v1::Job job = submit(tiny_simulation("slow"));
  ASSERT_EQ(wait_state(job.job_id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING);
  grpc::ClientContext ctx;
  v1::CancelJobRequest c;
  c.set_job_id(job.job_id());
  v1::Job after;
  ASSERT_TRUE(stub->CancelJob(&ctx, c, &after).ok());
  grpc::Status st;
  const auto seen = watch(*stub, job.job_id(), &st);
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(seen.back().state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(seen.back().error().code(), grpc::StatusCode::CANCELLED);
  EXPECT_FALSE(fs::exists(env->results_dir / job.job_id() / "tiny.fits"));
}

TEST_F(JobServiceTest, SubmissionIsIdempotentPerRequestId) {
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillRepeatedly(until_stopped);
  JobCores cores;
  cores.simulate = sim;
  start(cores);
  const v1::Job a = submit(tiny_simulation("same"));
  const v1::Job b = submit(tiny_simulation("same"));
  EXPECT_EQ(a.job_id(), b.job_id());
  grpc::Status st;
  submit(tiny_simulation("same", /*seed=*/2), &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_THAT(st.error_message(), ::testing::HasSubstr("same"));
  const v1::Job c = submit(tiny_simulation(""));
  const v1::Job d = submit(tiny_simulation(""));
  EXPECT_NE(c.job_id(), d.job_id());
  grpc::ClientContext ctx;
  v1::ListJobsResponse list;
  ASSERT_TRUE(stub->ListJobs(&ctx, {}, &list).ok());
  EXPECT_EQ(list.jobs_size(), 3);
}

TEST_F(JobServiceTest, UnknownJobsAreNotFound) {
  start({});
  grpc::Status st;
  get("job-nope", &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  grpc::ClientContext ctx;
  v1::CancelJobRequest c;
  c.set_job_id("job-nope");
  v1::Job j;
  EXPECT_EQ(stub->CancelJob(&ctx, c, &j).error_code(), grpc::StatusCode::NOT_FOUND);
  watch(*stub, "job-nope", &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  v1::SubmitJobRequest empty;
  submit(empty, &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(JobServiceTest, TheQueueIsBoundedAndQueuedJobsCancelAtOnce) {
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillRepeatedly(until_stopped);
  JobCores cores;
  cores.simulate = sim;
  start(cores, /*slots=*/1, /*max_queued=*/1);
  const v1::Job running = submit(tiny_simulation("r1"));
  ASSERT_EQ(wait_state(running.job_id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING);
  const v1::Job queued = submit(tiny_simulation("r2"));
  EXPECT_EQ(queued.state(), v1::JOB_STATE_QUEUED);
  grpc::Status st;
  submit(tiny_simulation("r3"), &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  grpc::ClientContext ctx;
  v1::CancelJobRequest c;
  c.set_job_id(queued.job_id());
  v1::Job j;
  ASSERT_TRUE(stub->CancelJob(&ctx, c, &j).ok());
  EXPECT_EQ(j.state(), v1::JOB_STATE_CANCELLED);
  // Shutdown stops the running job.
  service->shutdown();
  const v1::Job stopped = get(running.job_id());
  EXPECT_EQ(stopped.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(stopped.error().code(), grpc::StatusCode::UNAVAILABLE);
  submit(tiny_simulation("late"), &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST_F(JobServiceTest, ADrainingServerEndsWatchesWithUnavailable) {
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillOnce(until_stopped);
  JobCores cores;
  cores.simulate = sim;
  start(cores);
  const v1::Job job = submit(tiny_simulation("long"));
  ASSERT_EQ(wait_state(job.job_id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING);
  std::thread drain([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    env->admission->begin_drain();
  });
  grpc::Status st;
  const auto seen = watch(*stub, job.job_id(), &st);
  drain.join();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back().state(), v1::JOB_STATE_RUNNING);
  grpc::Status submitted;
  submit(tiny_simulation("after-drain"), &submitted);
  EXPECT_EQ(submitted.error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST_F(JobServiceTest, FailedJobsCarryTheirStatus) {
  start({});
  auto r = tiny_simulation("bad");
  r.mutable_simulate()->mutable_field()->set_rotation(7);
  const v1::Job job = submit(r);
  grpc::Status st;
  const auto seen = watch(*stub, job.job_id(), &st);
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(seen.back().state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(seen.back().error().code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(seen.back().error().message(), ::testing::HasSubstr("rotation"));
}

TEST_F(JobServiceTest, MeasureJobWritesTheCatalogueAsFits) {
  start({});
  // A simulated field with its PSF and noise images as the input, under the allowed root.
  v1::SubmitJobRequest sim = tiny_simulation("field");
  sim.mutable_simulate()->mutable_field()->set_size(256);
  sim.mutable_simulate()->mutable_field()->set_spacing(6);
  sim.mutable_simulate()->mutable_output()->set_server_output_path((base / "root").string());
  grpc::Status st;
  ASSERT_EQ(watch(*stub, submit(sim).job_id(), &st).back().state(), v1::JOB_STATE_SUCCEEDED);

  v1::SubmitJobRequest m;
  m.set_request_id("measure-1");
  auto* req = m.mutable_measure();
  req->mutable_image()->set_server_path((base / "root" / "tiny.fits").string());
  req->mutable_psf()->set_model(v1::PSF_MODEL_IMAGE);
  req->mutable_psf()->mutable_image()->set_server_path((base / "root" / "tiny_psf.fits").string());
  req->set_renoise(v1::RENOISE_MODE_NOISE_IMAGE);
  req->mutable_noise()->set_server_path((base / "root" / "tiny_noise.fits").string());
  const v1::Job job = submit(m);
  EXPECT_EQ(job.kind(), "measure");
  const v1::Job last = watch(*stub, job.job_id(), &st).back();
  ASSERT_EQ(last.state(), v1::JOB_STATE_SUCCEEDED) << last.error().message();
  ASSERT_EQ(last.result_location_size(), 1);
  EXPECT_EQ(last.result_location(0), (env->results_dir / job.job_id() / "tiny_anacal.fits").string());
  const io::Table t = io::read_fits_table(last.result_location(0));
  EXPECT_EQ(static_cast<std::int64_t>(t.num_rows()), last.measure_summary().detections());
  EXPECT_GT(t.num_rows(), 10u);

  req->mutable_image()->set_server_path("/etc/hostname");
  m.set_request_id("measure-2");
  const v1::Job denied = watch(*stub, submit(m).job_id(), &st).back();
  EXPECT_EQ(denied.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(denied.error().code(), grpc::StatusCode::PERMISSION_DENIED);
}

}  // namespace
}  // namespace anacal::server
