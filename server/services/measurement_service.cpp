#include "measurement_service.h"

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <future>
#include <random>
#include <sstream>

#include "anacal/config/config_builder.h"
#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "anacal/io/table.h"
#include "call_stop.h"
#include "client_identity.h"
#include "measure_request.h"
#include "stream_guard.h"
#include "status_mapping.h"
#include "upload_receiver.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using core::fail;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "raw_le columns are copied from memory");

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

v1::DataType dtype_of(const io::ColumnData& d) {
  switch (d.index()) {
    case 0: return v1::DATA_TYPE_FLOAT64;
    case 1: return v1::DATA_TYPE_FLOAT32;
    case 2: return v1::DATA_TYPE_INT32;
    case 3: return v1::DATA_TYPE_INT64;
    default: return v1::DATA_TYPE_BOOL;
  }
}

// Upper bound of the encoded bytes of one value (varints: 10 bytes for negative int32/int64).
std::size_t encoded_bytes(const io::ColumnData& d, bool raw) {
  switch (d.index()) {
    case 0: return 8;
    case 1: return 4;
    case 2: return raw ? 4 : 10;
    case 3: return raw ? 8 : 10;
    default: return 1;
  }
}

void to_card(const io::HeaderCard& c, v1::HeaderCard* out) {
  out->set_key(c.key);
  out->set_comment(c.comment);
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          out->set_kind(v1::HeaderCard::KIND_BOOL);
          out->set_value(v ? "T" : "F");
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          out->set_kind(v1::HeaderCard::KIND_INT);
          out->set_value(std::to_string(v));
        } else if constexpr (std::is_same_v<T, double>) {
          out->set_kind(v1::HeaderCard::KIND_DOUBLE);
          std::ostringstream s;
          s.precision(17);
          s << v;
          out->set_value(s.str());
        } else {
          out->set_kind(v1::HeaderCard::KIND_STRING);
          out->set_value(v);
        }
      },
      c.value);
}

void fill_column(const io::ColumnData& data, std::size_t first, std::size_t n, bool raw, v1::Column* out) {
  std::visit(
      [&](const auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if constexpr (std::is_same_v<T, bool>) {
          if (raw) {
            std::string bytes(n, '\0');
            for (std::size_t i = 0; i < n; ++i) bytes[i] = v[first + i] ? 1 : 0;
            out->set_raw_le(std::move(bytes));
          } else {
            auto* a = out->mutable_b1()->mutable_values();
            a->Reserve(static_cast<int>(n));
            for (std::size_t i = 0; i < n; ++i) a->AddAlreadyReserved(v[first + i]);
          }
        } else if (raw) {
          out->set_raw_le(std::string(reinterpret_cast<const char*>(v.data() + first), n * sizeof(T)));
        } else {
          google::protobuf::RepeatedField<T>* a;
          if constexpr (std::is_same_v<T, double>) a = out->mutable_f8()->mutable_values();
          else if constexpr (std::is_same_v<T, float>) a = out->mutable_f4()->mutable_values();
          else if constexpr (std::is_same_v<T, std::int32_t>) a = out->mutable_i4()->mutable_values();
          else a = reinterpret_cast<google::protobuf::RepeatedField<T>*>(out->mutable_i8()->mutable_values());
          a->Resize(static_cast<int>(n), T{});
          std::memcpy(a->mutable_data(), v.data() + first, n * sizeof(T));
        }
      },
      data);
}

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

struct MeasureCall {
  const ServiceEnv& env;
  UploadSpool& spool;
  const v1::MeasureImageRequest& request;
  grpc::ServerWriter<v1::MeasureEvent>* writer;
  CallStop& stop;
  StreamStallGuard& stall;
  Clock::time_point t0 = Clock::now();
  std::vector<MeasureInput> inputs;  // for scrub(); prepare_measure keeps the uploads alive

  // Uploads from the spool, server paths through the path policy.
  MeasureInput resolve(const v1::ImageSource& source, const std::string& field) {
    if (source.source_case() == v1::ImageSource::kUploadId) {
      const auto upload = spool.find(source.upload_id());
      MeasureInput in;
      in.path = upload->path.string();
      in.display_name = upload->file_name;
      in.sha256 = upload->sha256;  // verified on upload
      in.hold = upload;
      in.upload = true;
      inputs.push_back(in);
      return in;
    }
    MeasureInput in = server_path_resolver(env, "; upload the file")(source, field);
    inputs.push_back(in);
    return in;
  }

  // Spool paths in messages become the client's file names.
  std::string scrub(std::string message) const {
    for (const auto& in : inputs)
      if (in.upload) replace_all(message, in.path, in.display_name);
    return message;
  }

  bool write(const v1::MeasureEvent& event) {
    if (stop.stopped()) return false;
    if (!stall.write([&] { return writer->Write(event); })) {
      stop.write_failed();
      if (stall.stalled() && env.logger)
        env.logger->warn("[{}] MeasureImage: the client read nothing for {} s; the stream was cancelled",
                         request.request_id().empty() ? "-" : request.request_id(), stall.limit().count() / 1000.0);
      return false;
    }
    return true;
  }

  v1::MeasureEvent event() const {
    v1::MeasureEvent e;
    e.set_request_id(request.request_id());
    return e;
  }

  void progress(const std::string& stage, std::int64_t done, std::int64_t total, std::int64_t rows, double eta = -1) {
    v1::MeasureEvent e = event();
    auto* p = e.mutable_progress();
    p->set_stage(stage);
    p->set_done(done);
    p->set_total(total);
    p->set_rows_emitted(rows);
    p->set_elapsed_s(core::seconds_since(t0));
    p->set_eta_s(eta);
    write(e);
  }

  void log(v1::LogLevel level, const std::string& message) {
    v1::MeasureEvent e = event();
    e.mutable_log()->set_level(level);
    e.mutable_log()->set_message(message);
    write(e);
  }

  [[noreturn]] void stopped() {
    if (auto err = stop.stop_error()) throw *err;
    fail(ErrorCode::kCancelled, "the call was stopped");
  }

  // The catalogue file's bytes as FileChunk events (the file is the one the CLI would write).
  void stream_file(const io::Table& table, bool ecsv, const std::string& suggested) {
    const fs::path tmp = env.spool_dir / ("." + random_id() + (ecsv ? ".ecsv" : ".fits"));
    struct Remove {
      fs::path p;
      ~Remove() {
        std::error_code ec;
        fs::remove(p, ec);
      }
    } remove_tmp{tmp};
    write_catalogue(tmp.string(), table, ecsv, true);
    std::ifstream in(tmp, std::ios::binary);
    if (!in) fail(ErrorCode::kInternal, "cannot read back the catalogue written to " + tmp.string());
    const std::int64_t total = static_cast<std::int64_t>(fs::file_size(tmp));
    core::Sha256 sha;
    std::int64_t offset = 0;
    std::string buf(static_cast<std::size_t>(env.limits.chunk_bytes), '\0');
    do {
      in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
      const std::size_t n = static_cast<std::size_t>(in.gcount());
      sha.update(buf.data(), n);
      v1::MeasureEvent e = event();
      auto* f = e.mutable_file();
      f->set_name("catalog");
      f->set_file_name(suggested);
      f->set_offset(offset);
      f->set_data(buf.data(), n);
      offset += static_cast<std::int64_t>(n);
      if (offset >= total) {
        f->set_last(true);
        f->set_total_bytes(total);
        f->set_sha256(sha.hex_digest());
      }
      if (!write(e)) stopped();
    } while (offset < total);
  }

  // Columnar batches of at most output.batch_bytes (and half the message limit).
  void stream_columns(const io::Table& table, const v1::OutputOptions& output) {
    const std::size_t rows = table.num_rows();
    const bool raw = output.raw_columns();
    const std::int64_t chunk = env.limits.chunk_bytes;
    std::int64_t target = output.batch_bytes() > 0 ? std::min<std::int64_t>(output.batch_bytes(), chunk) : chunk;
    target = std::min<std::int64_t>(target, env.limits.max_message_bytes / 2);
    std::size_t row_bytes = 0;
    for (const auto& c : table.columns()) row_bytes += encoded_bytes(c.data, raw);
    const std::size_t overhead = 64 + 16 * table.columns().size();
    const std::size_t per_batch =
        std::max<std::size_t>(1, (static_cast<std::size_t>(target) > overhead ? static_cast<std::size_t>(target) - overhead : 1) /
                                     std::max<std::size_t>(1, row_bytes));
    auto last_progress = Clock::now();
    for (std::size_t first = 0; first < rows; first += per_batch) {
      if (stop.stopped()) stopped();
      const std::size_t n = std::min(per_batch, rows - first);
      v1::MeasureEvent e = event();
      auto* b = e.mutable_batch();
      b->set_name("catalog");
      b->set_first_row(static_cast<std::int64_t>(first));
      b->set_n_rows(static_cast<std::int32_t>(n));
      for (const auto& c : table.columns()) fill_column(c.data, first, n, raw, b->add_columns());
      if (!write(e)) stopped();
      if (Clock::now() - last_progress >= std::chrono::milliseconds(500)) {
        progress("stream", static_cast<std::int64_t>(first + n), static_cast<std::int64_t>(rows),
                 static_cast<std::int64_t>(first + n));
        last_progress = Clock::now();
      }
    }
  }

  void schema(const io::Table& table) {
    v1::MeasureEvent e = event();
    auto* schema = e.mutable_schema();
    schema->set_name("catalog");
    schema->set_total_rows(static_cast<std::int64_t>(table.num_rows()));
    for (const auto& c : table.columns()) {
      auto* cs = schema->add_columns();
      cs->set_name(c.name);
      cs->set_dtype(dtype_of(c.data));
      cs->set_unit(c.unit);
      cs->set_description(c.description);
    }
    // The cards the FITS writer adds (ORIGIN, versions, PIXCONV, XAXIS, YAXIS, SHEARCON) belong
    // to the catalogue's provenance too, so column clients see the same header as FITS readers.
    io::Header header = table.header();
    io::add_standard_cards(header);
    for (const auto& card : header.cards()) to_card(card, schema->add_header());
    if (!write(e)) stopped();
  }
};

}  // namespace

grpc::Status MeasurementServiceImpl::MeasureImage(grpc::ServerContext* context, const v1::MeasureImageRequest* request,
                                                  grpc::ServerWriter<v1::MeasureEvent>* writer) {
  CallStop stop(context, env_.shutdown);
  StreamStallGuard stall(context, std::chrono::milliseconds(static_cast<std::int64_t>(env_.limits.stream_stall_s * 1000)));
  MeasureCall call{env_, spool_, *request, writer, stop, stall, Clock::now(), {}};
  const std::string rid = request->request_id().empty() ? "-" : request->request_id();
  try {
    PreparedMeasure prepared =
        prepare_measure(*request, env_, [&](const v1::ImageSource& s, const std::string& f) { return call.resolve(s, f); });
    pipeline::MeasureRequest& req = prepared.request;
    const v1::OutputOptions& output = request->output();
    // The request's threads within a budget: the CPUs for the estimate, the slot's share to run.
    const int asked = req.threads;
    const auto threads_within = [&](int budget) { return asked > 0 ? std::min(asked, budget) : budget; };
    req.threads = threads_within(std::max(1, env_.cpus));
    const pipeline::MemoryEstimate memory = core_->estimate(req);
    if (env_.limits.max_request_bytes > 0 && memory.total() > env_.limits.max_request_bytes)
      fail(ErrorCode::kResourceExhausted, "MeasureImage " + prepared.image.display_name + ": estimated peak memory " +
                                              pipeline::describe(memory) + " exceeds max_request_bytes " +
                                              std::to_string(env_.limits.max_request_bytes) +
                                              " (use a smaller image, renoise none, or a server with a larger budget)");
    if (request->dry_run()) {
      // Inputs, settings and limits are valid; report what would run.
      v1::MeasureEvent e = call.event();
      auto* s = e.mutable_summary();
      s->set_request_id(request->request_id());
      s->set_nx(memory.nx);
      s->set_ny(memory.ny);
      s->set_threads(req.threads);
      s->set_memory_estimate_bytes(memory.total());
      s->set_settings_sha256(config::settings_sha256(req.settings));
      s->mutable_timings()->set_total_s(core::seconds_since(call.t0));
      call.write(e);
      return grpc::Status::OK;
    }

    // ---- admission and the core; the slot is given back before the catalogue streams, so a
    // client that reads slowly (or not at all) does not hold the server's work capacity.
    double queued_s = 0;
    pipeline::MeasureOutcome out;
    {
      Admission::Slot slot;
      if (env_.admission) slot = env_.admission->acquire(stop.token(), context->deadline());
      queued_s = slot ? slot.queued_seconds() : 0;
      req.threads = threads_within(slot ? slot.threads() : std::max(1, env_.cpus));
      req.stop = stop.token();
      core::Progress progress;
      req.progress = &progress;
      call.progress("measure", 0, 0, 0);
      auto task = std::async(std::launch::async, [this, &req] { return core_->measure(req); });
      auto last = Clock::now();
      while (task.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
        if (Clock::now() - last >= std::chrono::milliseconds(500)) {
          const core::Progress::Snapshot p = progress.snapshot();  // per patch / source batch
          call.progress(p.stage.empty() ? "measure" : p.stage, p.done, p.total, 0);
          last = Clock::now();
        }
      }
      try {
        out = task.get();
      } catch (const core::Error&) {
        if (stop.stopped()) call.stopped();
        throw;
      }
      req.progress = nullptr;
    }
    if (stop.stopped()) call.stopped();
    // Provenance names what the user gave, not the spool.
    io::Header& h = out.catalogue.header();
    if (prepared.image.upload) h.set("IMAGE", pipeline::card_text(file_base(prepared.image.display_name)), "measured image");
    if (req.renoise == pipeline::RenoiseMode::kNoiseImage && prepared.inputs.back().upload)
      h.set("NOISEIMG", pipeline::card_text(file_base(prepared.inputs.back().display_name)), "renoising noise image");
    for (const auto& w : out.warnings) call.log(v1::LOG_LEVEL_WARNING, call.scrub(w));

    // ---- the catalogue: file on the server, file bytes, or columnar batches
    io::Table subset;
    const io::Table& table = select_columns(out.catalogue, output.columns(), subset);
    call.schema(table);
    const auto tw = Clock::now();
    const v1::OutputFormat format = output.format();
    if (!prepared.server_output.empty()) {
      write_catalogue(prepared.server_output, table, prepared.ecsv, output.overwrite());
    } else if (format == v1::OUTPUT_FORMAT_FITS || format == v1::OUTPUT_FORMAT_ECSV) {
      const bool ecsv = format == v1::OUTPUT_FORMAT_ECSV;
      call.stream_file(table, ecsv,
                       fs::path(pipeline::default_catalogue_path(file_base(prepared.image.display_name), ecsv ? ".ecsv" : ".fits"))
                           .filename()
                           .string());
    } else {
      call.stream_columns(table, output);
    }

    // ---- summary
    v1::MeasureEvent e = call.event();
    auto* s = e.mutable_summary();
    fill_measure_summary(out, req, *s, [&call](std::string text) { return call.scrub(std::move(text)); });
    s->set_request_id(request->request_id());
    s->mutable_timings()->set_queued_s(queued_s);
    s->mutable_timings()->set_write_s(core::seconds_since(tw));
    s->mutable_timings()->set_total_s(core::seconds_since(call.t0));
    s->set_memory_estimate_bytes(memory.total());
    s->set_server_output_path(prepared.server_output);
    if (!call.write(e)) call.stopped();
    if (env_.logger)
      env_.logger->info("[{}] MeasureImage {}: {} rows, {:.3f} s", rid, prepared.image.display_name, table.num_rows(),
                        core::seconds_since(call.t0));
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception({.call = "MeasureImage",
                                        .log_what = "[" + rid + "] MeasureImage",
                                        .logger = env_.logger,
                                        .stopped = stop.stop_error(),
                                        .scrub = [&call](std::string text) { return call.scrub(std::move(text)); },
                                        .bad_alloc_is_resource_exhausted = true});
  }
}

}  // namespace anacal::server
