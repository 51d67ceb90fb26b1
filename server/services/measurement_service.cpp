#include "measurement_service.h"

#include <chrono>
#include <random>

#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "anacal/io/table.h"
#include "call_stop.h"
#include "catalogue_stream.h"
#include "client_identity.h"
#include "measure_request.h"
#include "measure_run.h"
#include "stream_guard.h"
#include "status_mapping.h"
#include "upload_receiver.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using core::fail;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

std::string random_id() {
  static std::mutex mutex;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(mutex);
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng()));
  return buf;
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  if (from.empty()) return;
  for (std::size_t at = 0; (at = s.find(from, at)) != std::string::npos; at += to.size()) s.replace(at, from.size(), to);
}

}  // namespace

// ---- the core ---------------------------------------------------------------------------------

namespace {

class RealCore final : public MeasurementCore {
 public:
  pipeline::MeasureOutcome measure(const pipeline::MeasureRequest& request) override {
    return pipeline::measure_image(request);
  }
  pipeline::MemoryEstimate estimate(const pipeline::MeasureRequest& request) override {
    return pipeline::estimate_measure_memory(request);
  }
};

std::string file_base(const std::string& display) { return fs::path(display).filename().string(); }

}  // namespace

std::shared_ptr<MeasurementCore> real_measurement_core() { return std::make_shared<RealCore>(); }

MeasurementServiceImpl::MeasurementServiceImpl(const ServiceEnv& env, std::shared_ptr<MeasurementCore> core)
    : env_(env),
      core_(std::move(core)),
      spool_(env.spool_dir, env.limits.max_spool_bytes, env.limits.upload_ttl_s, env.limits.max_spool_bytes_per_client) {
  if (!core_) core_ = real_measurement_core();
  // A daemon killed mid-upload or mid-stream left these; no upload survives a restart.
  const UploadSpool::Leftovers left = spool_.remove_leftovers();
  if (env_.logger && left.files > 0)
    env_.logger->info("spool {}: removed {} leftover file(s), {} bytes, of a previous run", env_.spool_dir.string(),
                      left.files, left.bytes);
}

// ---- UploadImage ------------------------------------------------------------------------------

grpc::Status MeasurementServiceImpl::UploadImage(grpc::ServerContext* context,
                                                 grpc::ServerReader<v1::UploadImageRequest>* reader,
                                                 v1::UploadImageResponse* response) {
  const std::string client = client_identity(*context);
  try {
    PendingUpload pending(spool_, client, random_id());
    const UploadRules rules{env_.limits.max_upload_bytes, env_.limits.chunk_bytes};
    const ReceivedUpload got = receive_upload(
        [&](v1::UploadImageRequest& m) { return reader->Read(&m); }, [&] { return context->IsCancelled(); },
        [&](std::int64_t total) { pending.reserve(total); }, rules, pending.path());
    pending.commit(got.file_name, got.bytes, got.sha256);
    response->set_upload_id(pending.id());
    response->set_bytes(got.bytes);
    response->set_sha256(got.sha256);
    response->set_expires_in_s(env_.limits.upload_ttl_s);
    if (env_.logger)
      env_.logger->info("upload {} ({}, {} bytes) stored for {}", pending.id(), got.file_name, got.bytes, client);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception({.call = "UploadImage", .logger = env_.logger});
  }
}

grpc::Status MeasurementServiceImpl::DeleteUpload(grpc::ServerContext*, const v1::DeleteUploadRequest* request,
                                                  v1::DeleteUploadResponse*) {
  spool_.expire();
  if (!spool_.remove(request->upload_id()))
    return to_grpc_status(core::Error(ErrorCode::kNotFound, "upload_id " + request->upload_id() + ": no such upload"));
  return grpc::Status::OK;
}

// ---- MeasureImage -----------------------------------------------------------------------------

namespace {

// The call's inputs: uploads from the spool, server paths through the path policy; scrub() turns
// spool paths in messages into the client's file names.
class CallInputs {
 public:
  CallInputs(const ServiceEnv& env, UploadSpool& spool) : env_(env), spool_(spool) {}

  InputResolver resolver() {
    return [this](const v1::ImageSource& source, const std::string& field) { return resolve(source, field); };
  }
  std::string scrub(std::string message) const {
    for (const auto& in : inputs_)
      if (in.upload) replace_all(message, in.path, in.display_name);
    return message;
  }

 private:
  MeasureInput resolve(const v1::ImageSource& source, const std::string& field) {
    MeasureInput in;
    if (source.source_case() == v1::ImageSource::kUploadId) {
      const auto upload = spool_.find(source.upload_id());
      in.path = upload->path.string();
      in.display_name = upload->file_name;
      in.sha256 = upload->sha256;  // verified on upload
      in.hold = upload;
      in.upload = true;
    } else {
      in = server_path_resolver(env_, "; upload the file")(source, field);
    }
    inputs_.push_back(in);
    return in;
  }

  const ServiceEnv& env_;
  UploadSpool& spool_;
  std::vector<MeasureInput> inputs_;  // for scrub(); prepare_measure keeps the uploads alive
};

// The call's event stream: every event carries the request id; a write the client does not take
// (gone, or stalled for limits.stream_stall_s) stops the call.
class MeasureEvents {
 public:
  MeasureEvents(const ServiceEnv& env, const v1::MeasureImageRequest& request,
                grpc::ServerWriter<v1::MeasureEvent>* writer, CallStop& stop, StreamStallGuard& stall)
      : env_(env), request_(request), writer_(writer), stop_(stop), stall_(stall) {}

  const Clock::time_point t0 = Clock::now();

  bool write(v1::MeasureEvent& event) {
    if (stop_.stopped()) return false;
    event.set_request_id(request_.request_id());
    if (!stall_.write([&] { return writer_->Write(event); })) {
      stop_.write_failed();
      if (stall_.stalled() && env_.logger)
        env_.logger->warn("[{}] MeasureImage: the client read nothing for {} s; the stream was cancelled",
                          request_.request_id().empty() ? "-" : request_.request_id(), stall_.limit().count() / 1000.0);
      return false;
    }
    return true;
  }
  // An event that must arrive (schema, summary): the call stops if it does not.
  void write_or_stop(v1::MeasureEvent event) {
    if (!write(event)) throw_stopped(stop_);
  }
  bool write_summary(v1::MeasureSummary summary) {
    v1::MeasureEvent e;
    summary.set_request_id(request_.request_id());
    *e.mutable_summary() = std::move(summary);
    return write(e);
  }
  void progress(const std::string& stage, std::int64_t done, std::int64_t total, std::int64_t rows) {
    v1::MeasureEvent e;
    auto* p = e.mutable_progress();
    p->set_stage(stage);
    p->set_done(done);
    p->set_total(total);
    p->set_rows_emitted(rows);
    p->set_elapsed_s(core::seconds_since(t0));
    p->set_eta_s(-1);
    write(e);
  }
  MeasureProgress measure_progress() {
    return [this](const std::string& stage, std::int64_t done, std::int64_t total) { progress(stage, done, total, 0); };
  }
  MeasureEventEmit emitter() {
    return [this](v1::MeasureEvent& e) { return write(e); };
  }
  StreamProgress stream_progress() {
    return [this](std::int64_t sent, std::int64_t rows) { progress("stream", sent, rows, sent); };
  }
  CatalogueStreamLimits stream_limits() const {
    return {.chunk_bytes = env_.limits.chunk_bytes, .max_message_bytes = env_.limits.max_message_bytes};
  }
  void warn(const std::string& message) {
    v1::MeasureEvent e;
    e.mutable_log()->set_level(v1::LOG_LEVEL_WARNING);
    e.mutable_log()->set_message(message);
    write(e);
  }

 private:
  const ServiceEnv& env_;
  const v1::MeasureImageRequest& request_;
  grpc::ServerWriter<v1::MeasureEvent>* writer_;
  CallStop& stop_;
  StreamStallGuard& stall_;
};

// Provenance names what the user gave, not the spool.
void name_client_files(io::Header& h, const PreparedMeasure& prepared) {
  if (prepared.image.upload) h.set("IMAGE", pipeline::card_text(file_base(prepared.image.display_name)), "measured image");
  // The masking inputs (the image itself for its own planes).
  if (prepared.mask.upload) h.set("MASK", pipeline::card_text(file_base(prepared.mask.display_name)), "pixel mask plane");
  if (prepared.variance.upload)
    h.set("VARPLANE", pipeline::card_text(file_base(prepared.variance.display_name)), "variance plane");
  if (prepared.star_catalog.upload)
    h.set("STARCAT", pipeline::card_text(file_base(prepared.star_catalog.display_name)),
          "bright-star catalogue (x, y, r pixels)");
  if (prepared.request.renoise == pipeline::RenoiseMode::kNoiseImage && prepared.inputs.back().upload)
    h.set("NOISEIMG", pipeline::card_text(file_base(prepared.inputs.back().display_name)), "renoising noise image");
  if (prepared.psf_grid_cube.upload)
    h.set("PSFGCUBE", pipeline::card_text(file_base(prepared.psf_grid_cube.display_name)),
          "PSF grid cube (FITS, plane c = iy * PSFGNX + ix)");
}

// Every text card (e.g. PSF, the PSF description naming its file) with upload spool paths replaced
// by the client's file names: a catalogue never tells a client where the server keeps its files.
template <typename Scrub>
void scrub_cards(io::Header& h, const Scrub& scrub) {
  for (const io::HeaderCard& card : std::vector<io::HeaderCard>(h.cards())) {
    const auto* text = std::get_if<std::string>(&card.value);
    if (!text) continue;
    std::string clean = scrub(*text);
    if (clean != *text) h.set(card.key, pipeline::card_text(clean), card.comment);
  }
}

// The summary's figures of this call (fill_measure_summary() has the measurement's).
void fill_call_figures(v1::MeasureSummary& s, const MeasureRun& run, const MeasureBudget& budget,
                       const PreparedMeasure& prepared, double write_s, double total_s) {
  s.mutable_timings()->set_queued_s(run.queued_s);
  s.mutable_timings()->set_write_s(write_s);
  s.mutable_timings()->set_total_s(total_s);
  s.set_memory_estimate_bytes(budget.memory.total());
  s.set_server_output_path(prepared.server_output);
}

// The name a streamed catalogue file suggests: the CLI's default for the client's image.
std::string streamed_file_name(const PreparedMeasure& prepared, const v1::OutputOptions& output) {
  const char* ext = output.format() == v1::OUTPUT_FORMAT_ECSV ? ".ecsv" : ".fits";
  return fs::path(pipeline::default_catalogue_path(file_base(prepared.image.display_name), ext)).filename().string();
}

}  // namespace

grpc::Status MeasurementServiceImpl::MeasureImage(grpc::ServerContext* context, const v1::MeasureImageRequest* request,
                                                  grpc::ServerWriter<v1::MeasureEvent>* writer) {
  CallStop stop(context, env_.shutdown);
  StreamStallGuard stall(context, std::chrono::milliseconds(static_cast<std::int64_t>(env_.limits.stream_stall_s * 1000)));
  MeasureEvents events(env_, *request, writer, stop, stall);
  CallInputs inputs(env_, spool_);
  const auto scrub = [&inputs](std::string text) { return inputs.scrub(std::move(text)); };
  const std::string rid = request->request_id().empty() ? "-" : request->request_id();
  try {
    PreparedMeasure prepared = prepare_measure(*request, env_, inputs.resolver());
    pipeline::MeasureRequest& req = prepared.request;
    const v1::OutputOptions& output = request->output();
    const MeasureBudget budget = budget_measure(*core_, env_, req, prepared.image.display_name);
    if (request->dry_run()) {
      events.write_summary(dry_run_summary(req, budget, core::seconds_since(events.t0)));
      return grpc::Status::OK;
    }
    MeasureRun run = run_admitted(*core_, env_, req, budget, stop, context->deadline(), events.measure_progress());
    name_client_files(run.outcome.catalogue.header(), prepared);
    scrub_cards(run.outcome.catalogue.header(), scrub);
    for (const auto& w : run.outcome.warnings) events.warn(scrub(w));

    // The catalogue: a file on the server, or streamed as file bytes or columnar batches.
    io::Table subset;
    const io::Table& table = select_columns(run.outcome.catalogue, output.columns(), subset);
    events.write_or_stop(catalogue_schema_event(table));
    const auto tw = Clock::now();
    if (!prepared.server_output.empty()) {
      write_catalogue(prepared.server_output, table, prepared.ecsv, output.overwrite());
    } else if (!stream_catalogue(table, output, streamed_file_name(prepared, output), events.stream_limits(),
                                 events.emitter(), events.stream_progress(), stop.token())) {
      throw_stopped(stop);
    }

    v1::MeasureSummary summary;
    fill_measure_summary(run.outcome, req, summary, scrub);
    fill_call_figures(summary, run, budget, prepared, core::seconds_since(tw), core::seconds_since(events.t0));
    if (!events.write_summary(std::move(summary))) throw_stopped(stop);
    if (env_.logger)
      env_.logger->info("[{}] MeasureImage {}: {} rows, {:.3f} s", rid, prepared.image.display_name, table.num_rows(),
                        core::seconds_since(events.t0));
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception({.call = "MeasureImage",
                                        .log_what = "[" + rid + "] MeasureImage",
                                        .logger = env_.logger,
                                        .stopped = stop.stop_error(),
                                        .scrub = scrub,
                                        .bad_alloc_is_resource_exhausted = true});
  }
}

}  // namespace anacal::server
