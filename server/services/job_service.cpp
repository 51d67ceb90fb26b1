#include "job_service.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <random>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/io/table.h"
#include "call_stop.h"
#include "file_stream.h"
#include "fit_service.h"
#include "measure_request.h"
#include "proto_convert.h"
#include "simulation_service.h"
#include "status_mapping.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
namespace fs = std::filesystem;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

bool terminal(v1::JobState s) {
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED || s == v1::JOB_STATE_CANCELLED;
}

std::string new_job_id() {
  static std::atomic<std::uint64_t> counter{0};
  std::random_device rd;
  std::ostringstream s;
  s << "job-" << std::hex << (static_cast<std::uint64_t>(rd()) << 16 ^ rd()) << "-" << std::dec << ++counter;
  return s.str();
}

void set_progress(v1::Job& job, const std::string& stage, double started) {
  auto* p = job.mutable_progress();
  p->set_stage(stage);
  p->set_elapsed_s(started > 0 ? unix_now() - started : 0);
  p->set_eta_s(-1);
}

// Wall-clock time of a directory's last change (0 if it cannot be read: expires at once).
double modified_unix_s(const fs::path& dir) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) return 0;
  return static_cast<double>(st.st_mtim.tv_sec) + 1e-9 * static_cast<double>(st.st_mtim.tv_nsec);
}

}  // namespace

struct JobServiceImpl::Record {
  v1::Job job;                  // guarded by mutex_
  v1::SubmitJobRequest request;
  std::string fingerprint;      // the serialised request, for idempotent resubmission
  std::stop_source cancel;      // CancelJob
  std::uint64_t version = 0;    // bumped on every change; WatchJob waits on it
};

JobServiceImpl::JobServiceImpl(const ServiceEnv& env, JobCores cores) : env_(env), cores_(std::move(cores)) {
  if (!env_.results_dir.empty()) {
    std::error_code ec;
    fs::create_directories(env_.results_dir, ec);
    lock_ = std::make_unique<ResultsDirLock>(env_.results_dir);
    load_journal();
  }
  const int workers = env_.admission ? std::max(1, env_.admission->slots()) : 1;
  for (int i = 0; i < workers; ++i) workers_.emplace_back([this](std::stop_token st) { worker_loop(st); });
}

JobServiceImpl::~JobServiceImpl() { shutdown(); }

void JobServiceImpl::load_journal() {
  const double now = unix_now();
  const double ttl = env_.limits.result_ttl_s;
  LoadedJournal journal = load_job_journal(env_.results_dir);
  for (const auto& w : journal.warnings)
    if (env_.logger) env_.logger->warn("jobs journal: {}", w);
  std::sort(journal.jobs.begin(), journal.jobs.end(), [](const JobEntry& a, const JobEntry& b) {
    return a.job.created_unix_s() != b.job.created_unix_s() ? a.job.created_unix_s() < b.job.created_unix_s()
                                                            : a.job.job_id() < b.job.job_id();
  });
  int finished = 0, requeued = 0, interrupted = 0, expired = 0;
  std::lock_guard lock(mutex_);
  for (auto& e : journal.jobs) {
    auto r = std::make_shared<Record>();
    r->job = std::move(e.job);
    r->request = std::move(e.request);
    r->fingerprint = std::move(e.fingerprint);
    const std::string id = r->job.job_id();
    if (r->job.state() == v1::JOB_STATE_RUNNING) {
      // Its work was cut off (crash, SIGKILL, power loss): outputs may be partial, so it is not run again.
      r->job.set_state(v1::JOB_STATE_FAILED);
      r->job.mutable_error()->set_code(grpc::StatusCode::UNAVAILABLE);
      r->job.mutable_error()->set_message("the server stopped while the job was running (crash or kill); submit it again");
      r->job.set_finished_unix_s(now);
      set_progress(r->job, "stopped", r->job.started_unix_s());
      persist_locked(*r);
      ++interrupted;
    } else if (terminal(r->job.state())) {
      if (now - r->job.finished_unix_s() > ttl) {
        std::error_code ec;
        fs::remove_all(env_.results_dir / id, ec);
        ++expired;
        continue;
      }
      ++finished;
    } else {
      // QUEUED: it never started, so running it now is what its client asked for.
      queue_.push_back(r);
      ++requeued;
    }
    if (!r->job.request_id().empty() && !by_request_id_.count(r->job.request_id()))
      by_request_id_[r->job.request_id()] = id;
    jobs_[id] = std::move(r);
  }
  int orphans_removed = 0;
  for (const auto& dir : journal.orphans) {
    const double expires = modified_unix_s(dir) + ttl;
    if (expires < now) {
      std::error_code ec;
      fs::remove_all(dir, ec);
      ++orphans_removed;
    } else {
      orphans_.push_back({dir, expires});
    }
  }
  if (env_.logger && (finished || requeued || interrupted || expired || !journal.orphans.empty()))
    env_.logger->info("jobs journal {}: {} finished job(s) kept, {} queued again, {} interrupted (now FAILED), {} expired "
                      "and removed, {} director(ies) without a record ({} removed, the rest at their TTL)",
                      env_.results_dir.string(), finished, requeued, interrupted, expired, journal.orphans.size(),
                      orphans_removed);
}

bool JobServiceImpl::persist_locked(const Record& r) {
  if (!lock_) return true;
  try {
    write_job_entry(env_.results_dir, JobEntry{r.job, r.request, r.fingerprint});
    return true;
  } catch (const core::Error& e) {
    if (env_.logger) env_.logger->error("job {}: its record was not written, a restart will not see this change: {}",
                                        r.job.job_id(), e.what());
    return false;
  }
}

bool JobServiceImpl::draining() const { return env_.admission && env_.admission->draining(); }

void JobServiceImpl::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && workers_.empty()) return;
    stopping_ = true;
    // Queued jobs stay QUEUED in the journal: the next start on this results directory runs them.
    if (!queue_.empty() && env_.logger)
      env_.logger->info("{} queued job(s) kept in {} for the next start", queue_.size(), env_.results_dir.string());
    for (auto& [id, r] : jobs_)
      if (r->job.state() == v1::JOB_STATE_RUNNING) r->cancel.request_stop();
  }
  changed_.notify_all();
  for (auto& w : workers_) w.request_stop();
  changed_.notify_all();
  workers_.clear();  // joins
}

std::shared_ptr<JobServiceImpl::Record> JobServiceImpl::find_locked(const std::string& job_id) const {
  const auto it = jobs_.find(job_id);
  if (it == jobs_.end()) core::fail(ErrorCode::kNotFound, "job_id: no job '" + job_id + "' (unknown or expired)");
  return it->second;
}

void JobServiceImpl::purge_expired_locked() {
  const double now = unix_now();
  const double ttl = env_.limits.result_ttl_s;
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    const auto& r = *it->second;
    if (terminal(r.job.state()) && now - r.job.finished_unix_s() > ttl) {
      std::error_code ec;
      if (lock_) fs::remove_all(env_.results_dir / it->first, ec);
      const auto rid = by_request_id_.find(r.job.request_id());
      if (rid != by_request_id_.end() && rid->second == it->first) by_request_id_.erase(rid);
      it = jobs_.erase(it);
    } else {
      ++it;
    }
  }
  std::erase_if(orphans_, [&](const Orphan& o) {
    if (o.expires_unix_s >= now) return false;
    std::error_code ec;
    fs::remove_all(o.dir, ec);
    return true;
  });
}

grpc::Status JobServiceImpl::SubmitJob(grpc::ServerContext*, const v1::SubmitJobRequest* request, v1::Job* response) {
  try {
    std::string kind;
    switch (request->work_case()) {
      case v1::SubmitJobRequest::kMeasure: kind = "measure"; break;
      case v1::SubmitJobRequest::kSimulate: kind = "simulate"; break;
      case v1::SubmitJobRequest::kFit: kind = "fit"; break;
      default: core::fail(ErrorCode::kInvalidArgument, "work: give measure, simulate or fit");
    }
    std::string fingerprint;
    request->SerializeToString(&fingerprint);
    std::lock_guard lock(mutex_);
    if (stopping_ || draining())
      core::fail(ErrorCode::kUnavailable, "the server is shutting down; submit the job elsewhere");
    purge_expired_locked();
    if (!request->request_id().empty()) {
      const auto it = by_request_id_.find(request->request_id());
      if (it != by_request_id_.end()) {
        const auto& r = *jobs_.at(it->second);
        if (r.fingerprint != fingerprint)
          core::fail(ErrorCode::kAlreadyExists, "request_id: '" + request->request_id() +
                                                    "' was already used for a different request (job " + it->second + ")");
        *response = r.job;
        return grpc::Status::OK;
      }
    }
    if (static_cast<int>(queue_.size()) >= env_.limits.max_queued_jobs)
      core::fail(ErrorCode::kResourceExhausted, "job queue full: " + std::to_string(queue_.size()) +
                                                    " jobs waiting (max_queued " + std::to_string(env_.limits.max_queued_jobs) + ")");
    auto r = std::make_shared<Record>();
    r->request = *request;
    r->fingerprint = std::move(fingerprint);
    std::string id;
    do {
      id = new_job_id();
    } while (jobs_.count(id) || (lock_ && fs::exists(env_.results_dir / id)));
    r->job.set_job_id(id);
    r->job.set_request_id(request->request_id());
    r->job.set_kind(kind);
    r->job.set_state(v1::JOB_STATE_QUEUED);
    r->job.set_created_unix_s(unix_now());
    set_progress(r->job, "queued", 0);
    // Accepted only once its record is on disk: a job the client was told about survives a restart.
    if (lock_) {
      try {
        write_job_entry(env_.results_dir, JobEntry{r->job, r->request, r->fingerprint});
      } catch (const core::Error&) {
        std::error_code ec;
        fs::remove_all(env_.results_dir / id, ec);
        throw;
      }
    }
    jobs_[r->job.job_id()] = r;
    if (!request->request_id().empty()) by_request_id_[request->request_id()] = r->job.job_id();
    queue_.push_back(r);
    *response = r->job;
    if (env_.logger) env_.logger->info("SubmitJob {}: {} job {}", request->request_id(), kind, r->job.job_id());
  } catch (...) {
    return status_of_current_exception({.call = "SubmitJob"});
  }
  changed_.notify_all();
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::GetJob(grpc::ServerContext*, const v1::GetJobRequest* request, v1::Job* response) {
  try {
    std::lock_guard lock(mutex_);
    purge_expired_locked();
    *response = find_locked(request->job_id())->job;
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception({.call = "GetJob"});
  }
}

grpc::Status JobServiceImpl::ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*, v1::ListJobsResponse* response) {
  std::lock_guard lock(mutex_);
  purge_expired_locked();
  std::vector<const v1::Job*> jobs;
  for (const auto& [id, r] : jobs_) jobs.push_back(&r->job);
  std::sort(jobs.begin(), jobs.end(), [](const v1::Job* a, const v1::Job* b) {
    return a->created_unix_s() != b->created_unix_s() ? a->created_unix_s() < b->created_unix_s() : a->job_id() < b->job_id();
  });
  for (const auto* j : jobs) *response->add_jobs() = *j;
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::CancelJob(grpc::ServerContext*, const v1::CancelJobRequest* request, v1::Job* response) {
  try {
    {
      std::lock_guard lock(mutex_);
      auto r = find_locked(request->job_id());
      if (r->job.state() == v1::JOB_STATE_QUEUED) {
        queue_.erase(std::remove(queue_.begin(), queue_.end(), r), queue_.end());
        r->job.set_state(v1::JOB_STATE_CANCELLED);
        r->job.mutable_error()->set_code(grpc::StatusCode::CANCELLED);
        r->job.mutable_error()->set_message("cancelled before it started");
        r->job.set_finished_unix_s(unix_now());
        ++r->version;
        persist_locked(*r);
      } else if (r->job.state() == v1::JOB_STATE_RUNNING) {
        r->cancel.request_stop();  // the worker records CANCELLED when the core has stopped
      }
      *response = r->job;
    }
    changed_.notify_all();
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception({.call = "CancelJob"});
  }
}

grpc::Status JobServiceImpl::WatchJob(grpc::ServerContext* context, const v1::WatchJobRequest* request,
                                      grpc::ServerWriter<v1::JobEvent>* writer) {
  try {
    std::shared_ptr<Record> r;
    {
      std::lock_guard lock(mutex_);
      r = find_locked(request->job_id());
    }
    std::uint64_t seen = 0;
    bool first = true;
    while (true) {
      v1::JobEvent event;
      {
        std::unique_lock lock(mutex_);
        // A draining server ends watches (they would otherwise hold the drain for a whole job).
        const auto ending = [&] { return stopping_ || draining(); };
        changed_.wait_for(lock, std::chrono::milliseconds(200),
                          [&] { return first || r->version != seen || ending() || context->IsCancelled(); });
        if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "WatchJob cancelled by the client");
        if (!first && r->version == seen) {
          if (ending()) return grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down; watch the job elsewhere or later");
          continue;
        }
        first = false;
        seen = r->version;
        *event.mutable_job() = r->job;
      }
      if (!writer->Write(event)) return grpc::Status(grpc::StatusCode::CANCELLED, "the client went away");
      if (terminal(event.job().state())) return grpc::Status::OK;
    }
  } catch (...) {
    return status_of_current_exception({.call = "WatchJob"});
  }
}

// A result file may be streamed if it lies in the job's own directory or passes the path policy
// (server output paths were checked at submit; the journal they come from is re-read at start).
grpc::Status JobServiceImpl::FetchJobResult(grpc::ServerContext* context, const v1::FetchJobResultRequest* request,
                                            grpc::ServerWriter<v1::FileChunk>* writer) {
  CallStop stop(context, env_.shutdown);
  try {
    std::vector<std::string> paths;
    {
      std::lock_guard lock(mutex_);
      purge_expired_locked();
      const std::shared_ptr<Record> r = find_locked(request->job_id());
      if (r->job.state() != v1::JOB_STATE_SUCCEEDED)
        core::fail(ErrorCode::kFailedPrecondition, "job " + request->job_id() + " is " + v1::JobState_Name(r->job.state()) +
                                                       ": only a succeeded job has results to fetch");
      paths.assign(r->job.result_location().begin(), r->job.result_location().end());
    }
    std::error_code ec;
    const fs::path own = fs::weakly_canonical(env_.results_dir / request->job_id(), ec);
    for (const std::string& p : paths) {
      fs::path file = fs::weakly_canonical(p, ec);
      const auto rel = file.lexically_relative(own);
      const bool inside = !ec && !rel.empty() && *rel.begin() != "..";
      if (!inside) file = env_.paths.input(p);  // kPermissionDenied outside the allowed roots
      if (!fs::is_regular_file(file))
        core::fail(ErrorCode::kNotFound, "job " + request->job_id() + ": result " + fs::path(p).filename().string() +
                                             " is gone from the server (its result TTL may have passed)");
      const std::string name = fs::path(p).filename().string();
      const bool ok = stream_file(file.string(), name, name, static_cast<std::size_t>(env_.limits.chunk_bytes),
                                  [&](const v1::FileChunk& chunk) {
                                    if (writer->Write(chunk)) return true;
                                    stop.write_failed();
                                    return false;
                                  },
                                  stop.token());
      if (!ok) throw core::Error(ErrorCode::kCancelled, "FetchJobResult: streaming stopped");
    }
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception({.call = "FetchJobResult", .logger = env_.logger, .stopped = stop.stop_error()});
  }
}

// A worker takes an Admission slot first and only then a job, so a job is RUNNING only while it
// holds a slot (the daemon's drain waits for busy slots) and a draining server starts no job: the
// queued ones stay QUEUED for the next start. At most one worker waits for a slot per queued job.
void JobServiceImpl::worker_loop(std::stop_token stop) {
  while (true) {
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, stop, [&] { return stopping_ || (!draining() && queue_.size() > acquiring_); });
      if (stop.stop_requested() || stopping_) return;
      ++acquiring_;
    }
    Admission::Slot slot;
    bool admitted = true;
    if (env_.admission) {
      try {
        slot = env_.admission->acquire(stop);
      } catch (const core::Error& e) {
        admitted = false;
        // A full admission queue means "try again shortly"; draining or stopping: the wait above decides.
        if (e.code() == ErrorCode::kResourceExhausted) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
    std::shared_ptr<Record> r;
    {
      std::lock_guard lock(mutex_);
      --acquiring_;
      if (admitted && !stopping_ && !draining() && !queue_.empty()) {
        r = queue_.front();
        queue_.pop_front();
        r->job.set_state(v1::JOB_STATE_RUNNING);
        r->job.set_started_unix_s(unix_now());
        set_progress(r->job, "running", r->job.started_unix_s());
        ++r->version;
        persist_locked(*r);
      }
    }
    changed_.notify_all();
    if (!r) continue;  // the slot, if any, goes back
    run(*r, std::move(slot));
    changed_.notify_all();
  }
}

void JobServiceImpl::run(Record& r, Admission::Slot slot) {
  CallStop stop(nullptr, env_.shutdown);
  std::stop_callback on_cancel(r.cancel.get_token(), [&stop] { stop.cancel(); });
  v1::JobState state = v1::JOB_STATE_SUCCEEDED;
  int code = 0;
  std::string message;
  try {
    execute(r, stop.token(), slot ? slot.threads() : 0);
    if (const auto why = stop.stop_error()) throw *why;
  } catch (...) {
    std::optional<core::Error> why = stop.stop_error();
    bool shutting_down = false;
    {
      std::lock_guard lock(mutex_);
      shutting_down = stopping_;
    }
    // The daemon's exit timeout (env.shutdown) or shutdown() stopped it: report that as the server's doing.
    if (why && (shutting_down || stop.reason() == CallStop::Reason::kServerShutdown))
      why = core::Error(ErrorCode::kUnavailable, "the server shut down and stopped the job before it finished; submit it again");
    state = why ? v1::JOB_STATE_CANCELLED : v1::JOB_STATE_FAILED;
    const grpc::Status status = status_of_current_exception({.call = "internal error", .stopped = why});
    code = status.error_code();
    message = status.error_message();
  }
  // Journaled before the slot goes back, so a drained daemon exits only after the record is on disk.
  std::lock_guard lock(mutex_);
  r.job.set_state(state);
  if (state != v1::JOB_STATE_SUCCEEDED) {
    r.job.mutable_error()->set_code(code);
    r.job.mutable_error()->set_message(message);
  }
  r.job.set_finished_unix_s(unix_now());
  set_progress(r.job, state == v1::JOB_STATE_SUCCEEDED ? "done" : "stopped", r.job.started_unix_s());
  ++r.version;
  persist_locked(r);
  if (env_.logger)
    env_.logger->info("job {} ({}): {}{}", r.job.job_id(), r.job.kind(), v1::JobState_Name(state),
                      message.empty() ? "" : ": " + message);
}

void JobServiceImpl::execute(Record& r, std::stop_token stop, int threads) {
  const std::string id = r.job.job_id();  // immutable after submit
  const fs::path dir = env_.results_dir / id;
  v1::Job result;  // the fields a successful job adds
  if (r.request.has_measure()) {
    const auto& m = r.request.measure();
    PreparedMeasure prepared = prepare_measure(m, env_, server_path_resolver(env_));  // as MeasureImage
    pipeline::MeasureRequest& req = prepared.request;
    req.stop = stop;
    if (req.threads <= 0 || (threads > 0 && req.threads > threads)) req.threads = threads;
    const pipeline::MeasureOutcome out = cores_.measure->measure(req);
    if (stop.stop_requested()) core::fail(ErrorCode::kCancelled, "stopped");
    std::string path = prepared.server_output;
    if (path.empty()) {
      fs::create_directories(dir);
      path = (dir / fs::path(pipeline::default_catalogue_path(req.image_path, prepared.ecsv ? ".ecsv" : ".fits")).filename())
                 .string();
    }
    io::Table subset;
    write_catalogue(path, select_columns(out.catalogue, m.output().columns(), subset), prepared.ecsv, m.output().overwrite());
    result.add_result_location(path);
    auto* s = result.mutable_measure_summary();
    fill_measure_summary(out, req, *s);
    s->set_request_id(m.request_id());
    s->set_server_output_path(path);
    s->mutable_timings()->set_total_s(out.total_seconds);
  } else if (r.request.has_simulate()) {
    const auto& q = r.request.simulate();
    pipeline::SimulationRequest req = simulation_request(q, env_);
    req.stop = stop;
    if (req.threads <= 0 || (threads > 0 && req.threads > threads)) req.threads = threads;
    const std::string stem = checked_stem(q.output_stem(), "simulation");
    fs::path out_dir = dir;
    if (!q.output().server_output_path().empty()) out_dir = env_.paths.output_directory(q.output().server_output_path());
    const auto paths = simulation_paths(req, out_dir, stem, q.output().overwrite());
    pipeline::check_simulation_outputs(paths);
    const pipeline::SimulationResult sim = cores_.simulate->simulate(req);
    if (stop.stop_requested()) core::fail(ErrorCode::kCancelled, "stopped");
    if (out_dir == dir) fs::create_directories(dir);
    *result.mutable_simulate_summary() = simulation_summary(sim);
    result.mutable_simulate_summary()->set_request_id(q.request_id());
    for (const auto& p : cores_.simulate->write(sim, paths)) {
      result.add_result_location(p);
      result.mutable_simulate_summary()->add_server_paths(p);
    }
  } else {
    v1::FitProfileResponse fit;
    run_fit_profile(*cores_.fit, env_, r.request.fit(), threads, fit);
    fs::create_directories(dir);
    const std::string path = (dir / "fit.json").string();
    {
      io::AtomicOutput out(path, true);
      std::ofstream f(out.temp_path(), std::ios::binary);
      f << fit.json();
      f.close();
      if (!f) core::fail(ErrorCode::kInternal, path + ": write failed");
      out.commit();
    }
    result.add_result_location(path);
    *result.mutable_fit_result() = std::move(fit);
  }
  std::lock_guard lock(mutex_);
  r.job.MergeFrom(result);
}

}  // namespace anacal::server
