#pragma once
// anacal.v1.JobService: long-running work that outlives one connection (docs/design/service.md §2.3).
// SubmitJob queues a measure, simulate or fit request and returns at once; a fixed set of worker
// threads (one per Admission slot) runs queued jobs, each inside an Admission slot (a job is
// RUNNING only once it holds one), with a stop token tripped by CancelJob or the server's
// shutdown. Outputs are written under env.results_dir/<job_id>/ (FITS, or fit.json) and kept for
// limits.result_ttl_s after the job ends (wall clock). Idempotent per request_id (a different
// request under a known id is ALREADY_EXISTS); at most limits.max_queued_jobs jobs wait (beyond:
// RESOURCE_EXHAUSTED).
//
// Jobs survive a restart on the same results directory (job_journal.h): every job's record is
// rewritten at submit and at each state change, and the constructor loads them. Finished jobs are
// served until their TTL; QUEUED ones are queued again (they never started, so running them is
// what the client asked for); RUNNING ones, whose work was cut off by a crash or kill, become
// FAILED (UNAVAILABLE, "the server stopped while the job was running"). Unreadable records are
// skipped with a warning; job directories without a record are removed after the TTL.
// While the Admission drains (SIGTERM) no job starts and queued ones stay queued in the journal;
// running ones go on until they end or the daemon's exit timeout trips env.shutdown.
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "anacal/v1/jobs.grpc.pb.h"
#include "job_journal.h"
#include "service_cores.h"
#include "service_env.h"

namespace anacal::server {

struct JobCores {
  std::shared_ptr<MeasureCore> measure = default_measure_core();
  std::shared_ptr<SimulationCore> simulate = default_simulation_core();
  std::shared_ptr<FitCore> fit = default_fit_core();
};

class JobServiceImpl final : public v1::JobService::Service {
 public:
  // Locks env.results_dir and loads its journal (core::Error if another service holds the lock).
  explicit JobServiceImpl(const ServiceEnv& env, JobCores cores = {});
  ~JobServiceImpl() override;  // = shutdown()
  JobServiceImpl(const JobServiceImpl&) = delete;
  JobServiceImpl& operator=(const JobServiceImpl&) = delete;

  grpc::Status SubmitJob(grpc::ServerContext* context, const v1::SubmitJobRequest* request, v1::Job* response) override;
  grpc::Status GetJob(grpc::ServerContext* context, const v1::GetJobRequest* request, v1::Job* response) override;
  grpc::Status ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* request,
                        v1::ListJobsResponse* response) override;
  grpc::Status CancelJob(grpc::ServerContext* context, const v1::CancelJobRequest* request, v1::Job* response) override;
  grpc::Status WatchJob(grpc::ServerContext* context, const v1::WatchJobRequest* request,
                        grpc::ServerWriter<v1::JobEvent>* writer) override;
  grpc::Status FetchJobResult(grpc::ServerContext* context, const v1::FetchJobResultRequest* request,
                              grpc::ServerWriter<v1::FileChunk>* writer) override;

  // Stops running jobs (journaled CANCELLED: stopped by the shutdown), leaves queued ones QUEUED
  // in the journal for the next start, and joins the workers (idempotent).
  void shutdown();

 private:
  struct Record;
  struct Orphan {
    std::filesystem::path dir;
    double expires_unix_s;
  };
  void load_journal();
  void worker_loop(std::stop_token stop);
  void run(Record& record, Admission::Slot slot);
  void execute(Record& record, std::stop_token stop, int threads);
  void purge_expired_locked();
  // Rewrites the job's record; false (logged) if it could not be written.
  bool persist_locked(const Record& record);
  bool draining() const;
  std::shared_ptr<Record> find_locked(const std::string& job_id) const;

  const ServiceEnv& env_;
  JobCores cores_;
  std::unique_ptr<ResultsDirLock> lock_;  // null when there is no results directory (no journal)
  mutable std::mutex mutex_;
  std::condition_variable_any changed_;
  std::map<std::string, std::shared_ptr<Record>> jobs_;
  std::map<std::string, std::string> by_request_id_;
  std::deque<std::shared_ptr<Record>> queue_;
  std::vector<Orphan> orphans_;  // job directories without a record, removed when they expire
  std::size_t acquiring_ = 0;     // workers waiting for an Admission slot for the queue
  bool stopping_ = false;
  std::vector<std::jthread> workers_;
};

}  // namespace anacal::server
