#pragma once
// What the JobService tests share: a tiny simulation request, a core that runs until stopped,
// WatchJob to the end, and a JobService fixture that can restart the service on the same results
// directory.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "anacal/core/error.h"
#include "job_service.h"
#include "service_fixture.h"

namespace anacal::server::testing {

// A simulation that runs until its stop token trips (or 10 s pass).
inline pipeline::SimulationResult until_stopped(const pipeline::SimulationRequest& r) {
  for (int i = 0; i < 1000 && !r.stop.stop_requested(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  core::fail(core::ErrorCode::kCancelled, "stopped");
}

inline v1::SubmitJobRequest tiny_simulation(const std::string& request_id, std::uint64_t seed = 1) {
  v1::SubmitJobRequest r;
  r.set_request_id(request_id);
  auto* s = r.mutable_simulate();
  s->set_output_stem("tiny");
  auto* f = s->mutable_field();
  f->set_size(96);
  f->set_seed(seed);
  f->set_layout(v1::LAYOUT_GRID);
  f->set_spacing(8);
  f->set_population(v1::POPULATION_FIXED);
  f->set_truth(true);
  f->set_psf_image(true);
  f->set_noise_image(true);
  f->set_noise_sigma(0.05);
  s->mutable_constant_shear()->set_g(0.02);
  s->set_threads(1);
  return r;
}

inline std::vector<v1::Job> watch(v1::JobService::Stub& stub, const std::string& id, grpc::Status* status) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto reader = stub.WatchJob(&ctx, [&] {
    v1::WatchJobRequest w;
    w.set_job_id(id);
    return w;
  }());
  std::vector<v1::Job> seen;
  v1::JobEvent e;
  while (reader->Read(&e)) seen.push_back(e.job());
  *status = reader->Finish();
  return seen;
}

class JobServiceFixture : public ServiceFixture<JobServiceImpl, v1::JobService> {
 protected:
  void start(JobCores cores, int slots = 2, int max_queued = 4) {
    make_test_env("jobs", slots, 8);
    env->limits.max_queued_jobs = max_queued;
    slots_ = slots;
    serve(std::make_unique<JobServiceImpl>(*env, std::move(cores)));
    connect_loopback();
  }
  // Stops the server and the service (as the daemon does at exit) and starts new ones, with a
  // fresh env (not draining) over the same directory; `ttl_s` > 0 sets result_ttl_s.
  void restart(JobCores cores = {}, double ttl_s = 0) {
    server.reset();
    service.reset();
    const int max_queued = env->limits.max_queued_jobs;
    env = make_env(base, slots_, 8);
    env->limits.max_queued_jobs = max_queued;
    if (ttl_s > 0) env->limits.result_ttl_s = ttl_s;
    if (logger) env->logger = logger;
    serve(std::make_unique<JobServiceImpl>(*env, std::move(cores)));
    connect_loopback();
  }
  v1::Job submit(const v1::SubmitJobRequest& r, grpc::Status* st = nullptr) {
    grpc::ClientContext ctx;
    v1::Job job;
    const auto s = stub->SubmitJob(&ctx, r, &job);
    if (st) *st = s;
    else EXPECT_TRUE(s.ok()) << s.error_message();
    return job;
  }
  v1::Job get(const std::string& id, grpc::Status* st = nullptr) {
    grpc::ClientContext ctx;
    v1::GetJobRequest g;
    g.set_job_id(id);
    v1::Job job;
    const auto s = stub->GetJob(&ctx, g, &job);
    if (st) *st = s;
    return job;
  }
  std::vector<v1::Job> list() {
    grpc::ClientContext ctx;
    v1::ListJobsResponse r;
    EXPECT_TRUE(stub->ListJobs(&ctx, {}, &r).ok());
    return {r.jobs().begin(), r.jobs().end()};
  }
  v1::Job wait_state(const std::string& id, v1::JobState state) {
    v1::Job j;
    for (int i = 0; i < 1000; ++i) {
      j = get(id);
      if (j.state() == state) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return j;
  }

  std::shared_ptr<spdlog::logger> logger;  // set before restart() to capture the service's log
  int slots_ = 2;
};

}  // namespace anacal::server::testing
