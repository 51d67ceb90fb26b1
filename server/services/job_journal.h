#pragma once
// The JobService's journal: what it needs to serve its jobs again after a restart.
//
// One record file per job, <results-dir>/<job_id>/job.pb, next to the job's outputs, replaced
// whole (temp file, fsync, rename, fsync of the directory) at submit and at every state change.
// Chosen over a single append-only journal because a job's record and its outputs then live and
// die together (expiry is one remove_all of the directory), nothing needs compacting, and a torn
// or damaged file can only lose its own job. Each record carries a magic, a format version and a
// SHA-256 of its contents, so corrupt or foreign files are recognised and skipped, never trusted.
//
// Also the results directory's lock: one daemon per results directory, since a second one would
// run the first one's queued jobs again and expire its results.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/v1/jobs.pb.h"

namespace anacal::server {

struct JobEntry {
  v1::Job job;                   // state, timestamps (unix seconds), results, error
  v1::SubmitJobRequest request;  // what to run (again, if it never started)
  std::string fingerprint;       // the request as submitted, serialised: request_id idempotency
};

inline constexpr const char* kJobRecordName = "job.pb";

// Job ids as JobServiceImpl makes them ("job-<hex>-<decimal>"): only directories so named are
// ever read or removed under the results directory.
bool is_job_id(std::string_view name);

std::string encode_job_entry(const JobEntry& entry);
// nullopt and `why` set if `bytes` is not an intact record of this format.
std::optional<JobEntry> decode_job_entry(std::string_view bytes, std::string* why);

// Writes <results_dir>/<job_id>/job.pb atomically (creating the directory); core::Error naming
// the file on failure (kResourceExhausted when the disk is full).
void write_job_entry(const std::filesystem::path& results_dir, const JobEntry& entry);

struct LoadedJournal {
  std::vector<JobEntry> jobs;                  // intact records, in no particular order
  std::vector<std::filesystem::path> orphans;  // job directories without an intact record
  std::vector<std::string> warnings;           // one per skipped record, naming its file
};

// Reads every <results_dir>/<job id>/job.pb; never throws for a bad record. Leftover temp files
// of an interrupted write are removed.
LoadedJournal load_job_journal(const std::filesystem::path& results_dir);

// flock() on <results_dir>/.anacald.lock for the object's lifetime; released by the kernel when
// the process dies, so a crash leaves no stale lock. kFailedPrecondition if another process (or
// another service object) holds it.
class ResultsDirLock {
 public:
  explicit ResultsDirLock(const std::filesystem::path& results_dir);
  ~ResultsDirLock();
  ResultsDirLock(const ResultsDirLock&) = delete;
  ResultsDirLock& operator=(const ResultsDirLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace anacal::server
