// A job's core throwing something other than core::Error: the job ends FAILED with INTERNAL
// through the one exception policy (server/status_mapping.h), and the service keeps serving.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "job_test_support.h"

namespace anacal::server {
namespace {

using namespace anacal::server::testing;
using ::testing::_;

using JobExceptionTest = JobServiceFixture;

// Protects: a library exception keeps today's job error text ("internal error: what()").
TEST_F(JobExceptionTest, AStandardExceptionFailsTheJobWithInternal) {
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillOnce([](const pipeline::SimulationRequest&) -> pipeline::SimulationResult {
    throw std::runtime_error("boom");
  });
  JobCores cores;
  cores.simulate = sim;
  start(cores);
  grpc::Status st;
  const auto seen = watch(*stub, submit(tiny_simulation("std")).job_id(), &st);
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(seen.back().state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(seen.back().error().code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(seen.back().error().message(), "internal error: boom");
}

// Protects: an exception of no standard type fails the job (before, it left the worker thread's
// catch blocks and std::terminate ended the daemon).
TEST_F(JobExceptionTest, AnExceptionOfUnknownTypeFailsTheJobInsteadOfTheDaemon) {
  auto sim = std::make_shared<MockSimulationCore>();
  EXPECT_CALL(*sim, simulate(_)).WillOnce([](const pipeline::SimulationRequest&) -> pipeline::SimulationResult {
    throw 42;
  });
  JobCores cores;
  cores.simulate = sim;
  start(cores);
  grpc::Status st;
  const auto seen = watch(*stub, submit(tiny_simulation("odd")).job_id(), &st);
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(seen.back().state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(seen.back().error().code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(seen.back().error().message(), "internal error: an exception of unknown type");
}

}  // namespace
}  // namespace anacal::server
