// `anacal-cli jobs ...`: long-running work on anacald that outlives the connection. Paths given
// to submit-measure are the server's (shared storage, under its allowed roots); results are
// written on the server (result_location) and kept for its result TTL.
#include <google/protobuf/util/json_util.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>

#include "anacal/core/error.h"
#include "anacal/v1/jobs.grpc.pb.h"
#include "jobs_command.h"
#include "remote_files.h"
#include "remote/remote.h"

namespace anacal::cli {
namespace {

std::string json_of(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = true;
  o.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

std::string state_name(v1::JobState s) {
  std::string n = v1::JobState_Name(s);
  const std::string prefix = "JOB_STATE_";
  return n.rfind(prefix, 0) == 0 ? n.substr(prefix.size()) : n;
}

std::string line_of(const v1::Job& j) {
  std::string line = j.job_id() + "  " + state_name(j.state()) + "  " + j.kind();
  if (!j.request_id().empty()) line += "  request " + j.request_id();
  if (!j.progress().stage().empty()) line += "  (" + j.progress().stage() + ")";
  for (const auto& p : j.result_location()) line += "\n  -> " + p;
  if (j.has_error() && j.error().code() != 0) line += "\n  error: " + j.error().message();
  return line;
}

std::string server_path(const std::string& p) { return p.empty() ? p : std::filesystem::absolute(p).lexically_normal().string(); }

std::unique_ptr<v1::JobService::Stub> stub_for(const GlobalOptions& g) {
  return v1::JobService::NewStub(remote::make_channel(g.remote));
}

// Exit status of a finished job: 0, the mapped code of its error, or 130 when cancelled.
int finish_code(const v1::Job& j) {
  if (j.state() == v1::JOB_STATE_SUCCEEDED) return 0;
  if (j.state() == v1::JOB_STATE_CANCELLED) return 130;
  return remote::exit_code_for_grpc(static_cast<grpc::StatusCode>(j.error().code()));
}

[[noreturn]] void exit_with(int code) { throw CLI::RuntimeError(code); }

int watch(const std::string& id, const GlobalOptions& global, const std::string& format) {
  auto stub = stub_for(global);
  remote::Call call(global.remote, std::chrono::hours(24 * 30));  // effectively none (docs/design/service.md §2.3)
  v1::WatchJobRequest w;
  w.set_job_id(id);
  auto reader = stub->WatchJob(&call.context(), w);
  remote::ProgressDisplay display(global.remote.progress, global.quiet);
  v1::JobEvent e;
  v1::Job last;
  while (reader->Read(&e)) {
    last = e.job();
    if (last.has_progress()) display.progress(last.progress());
  }
  display.finish();
  remote::check(reader->Finish(), "WatchJob", global.remote);
  std::cout << (format == "json" ? json_of(last) : line_of(last)) << '\n';
  return finish_code(last);
}

struct SubmitMeasureOptions {
  std::string image, hdu, psf, noise_image, output, request_id, format = "text";
  std::vector<std::string> config_files, overrides;
  std::int64_t noise_seed = -1;
  bool no_renoise = false, overwrite = false, wait = false;
  int threads = 0;
};

void submit_measure(const SubmitMeasureOptions& o, const GlobalOptions& global) {
  v1::SubmitJobRequest req;
  req.set_request_id(o.request_id);
  auto* m = req.mutable_measure();
  m->set_request_id(o.request_id);
  m->mutable_image()->set_server_path(server_path(o.image));
  m->mutable_image()->set_hdu(o.hdu);
  if (!o.psf.empty()) {
    m->mutable_psf()->set_model(v1::PSF_MODEL_IMAGE);
    m->mutable_psf()->mutable_image()->set_server_path(server_path(o.psf));
  }
  if (!o.noise_image.empty()) {
    m->set_renoise(v1::RENOISE_MODE_NOISE_IMAGE);
    m->mutable_noise()->set_server_path(server_path(o.noise_image));
  } else if (o.no_renoise) {
    m->set_renoise(v1::RENOISE_MODE_NONE);
  } else {
    m->set_renoise(v1::RENOISE_MODE_SEED);
    m->set_noise_seed(o.noise_seed >= 0 ? static_cast<std::uint64_t>(o.noise_seed) : 0);
  }
  for (const auto& f : o.config_files) {
    std::ifstream in(f);
    if (!in) core::fail(core::ErrorCode::kNotFound, f + ": cannot read");
    m->mutable_estimator()->add_yaml(std::string(std::istreambuf_iterator<char>(in), {}));
  }
  for (const auto& s : o.overrides) m->mutable_estimator()->add_overrides(s);
  if (!o.output.empty()) m->mutable_output()->set_server_output_path(server_path(o.output));
  m->mutable_output()->set_overwrite(o.overwrite);
  m->set_threads(o.threads);
  auto stub = stub_for(global);
  v1::Job job;
  {
    remote::Call call(global.remote, std::chrono::seconds(60));
    remote::check(stub->SubmitJob(&call.context(), req, &job), "SubmitJob", global.remote);
  }
  if (!o.wait) {
    std::cout << (o.format == "json" ? json_of(job) : job.job_id()) << '\n';
    return;
  }
  note(global, "submitted " + job.job_id());
  const int code = watch(job.job_id(), global, o.format);
  if (code != 0) exit_with(code);
}

// `jobs fetch`: the outputs of a succeeded job into DIR, named as on the server. Every target is
// checked before the download and the files appear only once all arrived whole (StreamedFiles).
void fetch(const std::string& id, const std::string& dir, bool overwrite, const GlobalOptions& global) {
  auto stub = stub_for(global);
  v1::Job job;
  {
    remote::Call call(global.remote, std::chrono::seconds(30));
    v1::GetJobRequest g;
    g.set_job_id(id);
    remote::check(stub->GetJob(&call.context(), g, &job), "GetJob", global.remote);
  }
  if (job.state() != v1::JOB_STATE_SUCCEEDED)
    core::fail(core::ErrorCode::kFailedPrecondition,
               "job " + id + " is " + state_name(job.state()) + ": only a succeeded job has results to fetch");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir))
    core::fail(core::ErrorCode::kPermissionDenied, dir + ": not a directory we can create or use");
  std::map<std::string, std::string> targets;
  for (const std::string& p : job.result_location()) {
    const std::string name = std::filesystem::path(p).filename().string();
    if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos || targets.count(name))
      core::fail(core::ErrorCode::kDataLoss, "job " + id + ": the server lists an unusable result name '" + p + "'");
    const std::string local = (std::filesystem::path(dir) / name).string();
    if (!overwrite && std::filesystem::exists(local))
      core::fail(core::ErrorCode::kAlreadyExists, local + ": exists (give --overwrite to replace it)");
    targets.emplace(name, local);
  }
  StreamedFiles files(targets, overwrite);
  remote::Call call(global.remote, std::chrono::hours(1));
  v1::FetchJobResultRequest r;
  r.set_job_id(id);
  auto reader = stub->FetchJobResult(&call.context(), r);
  v1::FileChunk chunk;
  while (reader->Read(&chunk)) files.add(chunk);
  remote::check(reader->Finish(), "FetchJobResult", global.remote);
  files.commit_all();
  for (const auto& [name, local] : targets) std::cout << local << '\n';
}

}  // namespace

void register_jobs(CLI::App& app, const GlobalOptions& global) {
  CLI::App* jobs = app.add_subcommand("jobs", "Long-running work on anacald (submit, list, get, cancel, watch, fetch)");
  jobs->require_subcommand(1);

  auto m = std::make_shared<SubmitMeasureOptions>();
  CLI::App* sm = jobs->add_subcommand("submit-measure", "Queue a measurement of a server-side image; prints the job id");
  sm->add_option("image", m->image, "Image FITS path on the server (shared storage)")->required();
  sm->add_option("--hdu", m->hdu, "HDU index or EXTNAME (default: the first image)");
  sm->add_option("--psf", m->psf, "PSF image on the server");
  auto* ni = sm->add_option("--noise-image", m->noise_image, "Renoising noise image on the server");
  auto* ns = sm->add_option("--noise-seed", m->noise_seed, "Renoise with a generated noise image of this seed");
  auto* nr = sm->add_flag("--no-renoise", m->no_renoise, "No renoising");
  ni->excludes(ns)->excludes(nr);
  ns->excludes(nr);
  sm->add_option("--config", m->config_files, "YAML settings file (sent to the server; repeatable)")->check(CLI::ExistingFile);
  sm->add_option("--set", m->overrides, "Override one setting (repeatable)")->type_name("KEY=VALUE");
  sm->add_option("-o,--output", m->output, "Catalogue path on the server (default: the job's results directory)");
  sm->add_flag("--overwrite", m->overwrite, "Replace an existing catalogue");
  sm->add_option("--request-id", m->request_id, "Idempotency key: the same id and request give the same job");
  sm->add_option("--threads", m->threads, "Threads (0 = the server's share)");
  sm->add_flag("--wait", m->wait, "Watch the job until it ends (exit status from its state)");
  sm->add_option("--format", m->format, "text or json")->check(CLI::IsMember({"text", "json"}));
  sm->callback([m, &global] { submit_measure(*m, global); });

  CLI::App* ls = jobs->add_subcommand("list", "The server's jobs, oldest first");
  auto list_format = std::make_shared<std::string>("text");
  ls->add_option("--format", *list_format, "text or json")->check(CLI::IsMember({"text", "json"}));
  ls->callback([list_format, &global] {
    auto stub = stub_for(global);
    remote::Call call(global.remote, std::chrono::seconds(30));
    v1::ListJobsResponse r;
    remote::check(stub->ListJobs(&call.context(), {}, &r), "ListJobs", global.remote);
    if (*list_format == "json") {
      std::cout << json_of(r) << '\n';
      return;
    }
    for (const auto& j : r.jobs()) std::cout << line_of(j) << '\n';
  });

  {
    auto id = std::make_shared<std::string>();
    auto dir = std::make_shared<std::string>(".");
    auto overwrite = std::make_shared<bool>(false);
    CLI::App* f = jobs->add_subcommand("fetch", "Download a succeeded job's output files into a directory");
    f->add_option("job_id", *id, "Job id (from submit or list)")->required();
    f->add_option("-o,--output-dir", *dir, "Directory for the files (created if missing); names as on the server");
    f->add_flag("--overwrite", *overwrite, "Replace files that exist");
    f->callback([id, dir, overwrite, &global] { fetch(*id, *dir, *overwrite, global); });
  }

  for (const char* name : {"get", "cancel", "watch"}) {
    auto id = std::make_shared<std::string>();
    auto format = std::make_shared<std::string>("text");
    const std::string verb = name;
    CLI::App* c = jobs->add_subcommand(name, verb == "get"      ? "A job's state, progress and results"
                                             : verb == "cancel" ? "Cancel a job (queued: at once; running: stops its work)"
                                                                : "Follow a job until it ends (exit status from its state)");
    c->add_option("job_id", *id, "Job id (from submit or list)")->required();
    c->add_option("--format", *format, "text or json")->check(CLI::IsMember({"text", "json"}));
    c->callback([verb, id, format, &global] {
      if (verb == "watch") {
        const int code = watch(*id, global, *format);
        if (code != 0) exit_with(code);
        return;
      }
      auto stub = stub_for(global);
      remote::Call call(global.remote, std::chrono::seconds(30));
      v1::Job j;
      if (verb == "get") {
        v1::GetJobRequest g;
        g.set_job_id(*id);
        remote::check(stub->GetJob(&call.context(), g, &j), "GetJob", global.remote);
      } else {
        v1::CancelJobRequest g;
        g.set_job_id(*id);
        remote::check(stub->CancelJob(&call.context(), g, &j), "CancelJob", global.remote);
      }
      std::cout << (*format == "json" ? json_of(j) : line_of(j)) << '\n';
    });
  }
}

}  // namespace anacal::cli
