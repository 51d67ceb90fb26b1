#include "measurement_service.h"

#include <yaml-cpp/yaml.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <future>
#include <random>
#include <sstream>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "anacal/io/table.h"
#include "call_stop.h"
#include "client_identity.h"
#include "status_mapping.h"
#include "upload_receiver.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using core::fail;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "raw_le columns are copied from memory");

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string random_id() {
  static std::mutex mutex;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(mutex);
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng()));
  return buf;
}

std::string num(double v) {
  if (std::isnan(v)) return "none";
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  if (from.empty()) return;
  for (std::size_t at = 0; (at = s.find(from, at)) != std::string::npos; at += to.size()) s.replace(at, from.size(), to);
}

// ---- settings ---------------------------------------------------------------------------------

bool yaml_sets_preset(const std::string& text) {
  try {
    const YAML::Node node = YAML::Load(text);
    return node.IsMap() && node["preset"];
  } catch (const YAML::Exception&) {
    return false;  // ConfigBuilder reports the syntax error with its origin
  }
}

bool override_sets_preset(const std::string& assignment) {
  std::string key = assignment.substr(0, assignment.find('='));
  while (!key.empty() && key.back() == ' ') key.pop_back();
  while (!key.empty() && key.front() == ' ') key.erase(key.begin());
  return key == "preset";
}

// The dump of `s` without the preset and the fpfs block, for requests that choose a preset.
std::string dump_without_fpfs(const config::Settings& s) {
  std::istringstream in(config::dump_yaml(s, /*with_comments=*/false));
  std::string out;
  bool skipping = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("preset:", 0) == 0) continue;
    if (line.rfind("fpfs:", 0) == 0) {
      skipping = true;
      continue;
    }
    if (skipping && (line.empty() || line[0] == ' ')) continue;
    skipping = false;
    out += line + "\n";
  }
  return out;
}

}  // namespace

config::Settings layered_settings(const config::Settings& defaults, const v1::EstimatorConfig& e,
                                  const std::vector<std::string>& extra) {
  std::vector<std::string> typed;
  auto add = [&](const char* key, const std::string& value) { typed.push_back(std::string(key) + "=" + value); };
  if (e.preset() == v1::ESTIMATOR_PRESET_ANACAL_071) add("preset", "anacal071");
  if (e.preset() == v1::ESTIMATOR_PRESET_PAPER_TABLE1) add("preset", "paper_table1");
  if (e.has_npix()) add("fpfs.npix", std::to_string(e.npix()));
  if (e.has_sigma_shapelets()) add("fpfs.sigma_shapelets", num(e.sigma_shapelets()));
  if (e.has_kmax_thres()) add("fpfs.kmax_thres", num(e.kmax_thres()));
  if (e.has_bound()) add("fpfs.bound", std::to_string(e.bound()));
  if (e.has_fthres()) add("fpfs.fthres", num(e.fthres()));
  if (e.has_pthres()) add("fpfs.pthres", num(e.pthres()));
  if (e.has_snr_min()) add("fpfs.snr_min", num(e.snr_min()));
  if (e.has_r2_min()) add("fpfs.r2_min", num(e.r2_min()));
  if (e.has_omega_r2()) add("fpfs.omega_r2", num(e.omega_r2()));
  if (e.has_v_min()) add("fpfs.v_min", num(e.v_min()));
  if (e.has_omega_v()) add("fpfs.omega_v", num(e.omega_v()));
  if (e.has_c0()) add("fpfs.c0", num(e.c0()));
  if (e.has_m00_max()) add("fpfs.m00_max", std::isnan(e.m00_max()) || e.m00_max() < 0 ? "none" : num(e.m00_max()));
  if (e.has_mag_zero()) add("observation.mag_zero", num(e.mag_zero()));
  if (e.has_noise_variance()) add("observation.noise_variance", num(e.noise_variance()));
  if (e.has_pixel_scale()) add("observation.pixel_scale", num(e.pixel_scale()));

  bool preset = e.preset() != v1::ESTIMATOR_PRESET_UNSPECIFIED;
  for (const auto& y : e.yaml()) preset = preset || yaml_sets_preset(y);
  for (const auto& o : e.overrides()) preset = preset || override_sets_preset(o);

  config::ConfigBuilder builder;
  builder.add_yaml_text(preset ? dump_without_fpfs(defaults) : config::dump_yaml(defaults, false), "server defaults");
  for (int i = 0; i < e.yaml_size(); ++i) builder.add_yaml_text(e.yaml(i), "estimator.yaml[" + std::to_string(i) + "]");
  for (const auto& o : e.overrides()) builder.add_override(o);
  for (const auto& o : typed) builder.add_override(o);
  for (const auto& o : extra) builder.add_override(o);
  return builder.build();
}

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

// A resolved input file: its path on this machine and the name the user knows it by.
struct Input {
  std::string path;
  std::string display_name;  // the client's file name for uploads
  std::shared_ptr<UploadSpool::Entry> upload;  // keeps the spool file alive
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

// The requested subset of columns (a copy only when a subset is asked for).
const io::Table& select_columns(const io::Table& table, const google::protobuf::RepeatedPtrField<std::string>& names,
                                io::Table& out) {
  if (names.empty()) return table;
  for (const auto& name : names) {
    const io::Column* c = table.find(name);
    if (!c) {
      std::string known;
      for (const auto& k : table.columns()) known += (known.empty() ? "" : ", ") + k.name;
      fail(ErrorCode::kInvalidArgument, "output.columns: no column '" + name + "' (known: " + known + ")");
    }
    out.add(c->name, c->data, c->unit, c->description);
  }
  out.header() = table.header();
  return out;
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
  std::int64_t reserved = 0;
  fs::path part;
  const std::string client = client_identity(*context);
  try {
    const std::string id = random_id();
    part = env_.spool_dir / ("." + id + ".part");
    const UploadRules rules{env_.limits.max_upload_bytes, env_.limits.chunk_bytes};
    const ReceivedUpload got = receive_upload(
        [&](v1::UploadImageRequest& m) { return reader->Read(&m); }, [&] { return context->IsCancelled(); },
        [&](std::int64_t total) {
          spool_.reserve(client, total);
          reserved = total;
        },
        rules, part);
    const std::int64_t total = got.bytes;
    const std::string& name = got.file_name;
    const std::string& digest = got.sha256;
    const fs::path final_path = env_.spool_dir / (id + ".fits");
    fs::rename(part, final_path);
    part.clear();
    spool_.add(client, id, name, final_path, total, digest);
    reserved = 0;  // the entry owns the bytes now
    response->set_upload_id(id);
    response->set_bytes(total);
    response->set_sha256(digest);
    response->set_expires_in_s(env_.limits.upload_ttl_s);
    if (env_.logger) env_.logger->info("upload {} ({}, {} bytes) stored for {}", id, name, total, client);
    return grpc::Status::OK;
  } catch (const core::Error& e) {
    if (!part.empty()) {
      std::error_code ec;
      fs::remove(part, ec);
    }
    if (reserved) spool_.unreserve(client, reserved);
    if (env_.logger) env_.logger->warn("UploadImage failed: {}", e.what());
    return to_grpc_status(e);
  } catch (const std::exception& e) {
    if (!part.empty()) {
      std::error_code ec;
      fs::remove(part, ec);
    }
    if (reserved) spool_.unreserve(client, reserved);
    if (env_.logger) env_.logger->error("UploadImage: {}", e.what());
    return to_grpc_status(core::Error(ErrorCode::kInternal, std::string("UploadImage: ") + e.what()));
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
  Clock::time_point t0 = Clock::now();
  std::vector<Input> inputs;  // keeps uploads alive for the call

  Input resolve(const v1::ImageSource& source, const std::string& field) {
    Input in;
    if (source.source_case() == v1::ImageSource::kUploadId) {
      in.upload = spool.find(source.upload_id());
      in.path = in.upload->path.string();
      in.display_name = in.upload->file_name;
    } else if (source.source_case() == v1::ImageSource::kServerPath) {
      if (!env.paths.enabled())
        fail(ErrorCode::kPermissionDenied, field + ".server_path " + source.server_path() +
                                               ": this server allows no server paths (no --allowed-root); upload the file");
      in.path = env.paths.input(source.server_path()).string();
      in.display_name = in.path;
    } else {
      fail(ErrorCode::kInvalidArgument, field + ": give server_path or upload_id");
    }
    if (!source.weight_hdu().empty() || !source.mask_hdu().empty())
      fail(ErrorCode::kUnimplemented, field + ": weight_hdu and mask_hdu are not implemented in v1");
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
    if (!writer->Write(event)) {
      stop.write_failed();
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
    p->set_elapsed_s(since(t0));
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
};

}  // namespace

grpc::Status MeasurementServiceImpl::MeasureImage(grpc::ServerContext* context, const v1::MeasureImageRequest* request,
                                                  grpc::ServerWriter<v1::MeasureEvent>* writer) {
  CallStop stop(context, env_.shutdown);
  MeasureCall call{env_, spool_, *request, writer, stop, Clock::now(), {}};
  const std::string rid = request->request_id().empty() ? "-" : request->request_id();
  try {
    const v1::OutputOptions& output = request->output();
    // ---- inputs and settings
    const Input image = call.resolve(request->image(), "image");
    pipeline::MeasureRequest req;
    req.image_path = image.path;
    if (image.upload) req.image_sha256 = image.upload->sha256;  // verified on upload
    req.hdu = io::HduSelector::parse(request->image().hdu());
    std::vector<std::string> extra;
    const v1::PsfSpec& psf = request->psf();
    switch (psf.model()) {
      case v1::PSF_MODEL_UNSPECIFIED: break;
      case v1::PSF_MODEL_MOFFAT:
      case v1::PSF_MODEL_GAUSSIAN:
        extra.push_back(std::string("observation.psf.model=") + (psf.model() == v1::PSF_MODEL_MOFFAT ? "moffat" : "gaussian"));
        if (psf.fwhm() != 0) extra.push_back("observation.psf.fwhm=" + num(psf.fwhm()));
        if (psf.beta() != 0) extra.push_back("observation.psf.beta=" + num(psf.beta()));
        break;
      case v1::PSF_MODEL_IMAGE: {
        const Input p = call.resolve(psf.image(), "psf.image");
        extra.push_back("observation.psf.model=image");
        extra.push_back("observation.psf.file=" + quoted(p.path));
        if (!psf.image().hdu().empty()) extra.push_back("observation.psf.hdu=" + quoted(psf.image().hdu()));
        break;
      }
      default: fail(ErrorCode::kInvalidArgument, "psf.model: unknown value " + std::to_string(psf.model()));
    }
    req.settings = layered_settings(env_.default_settings, request->estimator(), extra);
    switch (request->renoise()) {
      case v1::RENOISE_MODE_UNSPECIFIED:
      case v1::RENOISE_MODE_SEED:
        req.renoise = pipeline::RenoiseMode::kSeed;
        req.noise_seed = request->noise_seed();
        break;
      case v1::RENOISE_MODE_NONE: req.renoise = pipeline::RenoiseMode::kNone; break;
      case v1::RENOISE_MODE_NOISE_IMAGE: {
        const Input n = call.resolve(request->noise(), "noise");
        req.renoise = pipeline::RenoiseMode::kNoiseImage;
        req.noise_image_path = n.path;
        if (n.upload) req.noise_image_sha256 = n.upload->sha256;
        break;
      }
      default: fail(ErrorCode::kInvalidArgument, "renoise: unknown value " + std::to_string(request->renoise()));
    }
    if (request->noise().source_case() != v1::ImageSource::SOURCE_NOT_SET &&
        request->renoise() != v1::RENOISE_MODE_NOISE_IMAGE)
      fail(ErrorCode::kInvalidArgument, "noise is given but renoise is not RENOISE_MODE_NOISE_IMAGE");
    req.max_pixels = env_.limits.max_pixels;
    if (request->threads() < 0) fail(ErrorCode::kInvalidArgument, "threads must be >= 0");
    if (output.batch_bytes() < 0) fail(ErrorCode::kInvalidArgument, "output.batch_bytes must be >= 0");
    const v1::OutputFormat format = output.format();
    if (format != v1::OUTPUT_FORMAT_UNSPECIFIED && format != v1::OUTPUT_FORMAT_COLUMNS && format != v1::OUTPUT_FORMAT_FITS &&
        format != v1::OUTPUT_FORMAT_ECSV)
      fail(ErrorCode::kInvalidArgument, "output.format: unknown value " + std::to_string(format));
    std::string server_output;
    if (!output.server_output_path().empty()) {
      if (!env_.paths.enabled())
        fail(ErrorCode::kPermissionDenied, "output.server_output_path: this server allows no server paths (no --allowed-root)");
      server_output = env_.paths.output(output.server_output_path()).string();
      if (!output.overwrite() && fs::exists(server_output))
        fail(ErrorCode::kAlreadyExists, "output.server_output_path " + server_output + " exists (set output.overwrite)");
    }
    // The request's threads within a budget: the CPUs for the estimate, the slot's share to run.
    const auto threads_within = [&](int budget) {
      return request->threads() > 0 ? std::min(request->threads(), budget) : budget;
    };
    req.threads = threads_within(std::max(1, env_.cpus));
    const pipeline::MemoryEstimate memory = core_->estimate(req);
    if (env_.limits.max_request_bytes > 0 && memory.total() > env_.limits.max_request_bytes)
      fail(ErrorCode::kResourceExhausted, "MeasureImage " + image.display_name + ": estimated peak memory " +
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
      s->mutable_timings()->set_total_s(since(call.t0));
      call.write(e);
      return grpc::Status::OK;
    }

    // ---- admission and the core
    Admission::Slot slot;
    if (env_.admission) slot = env_.admission->acquire(stop.token(), context->deadline());
    const int budget = slot ? slot.threads() : std::max(1, env_.cpus);
    req.threads = threads_within(budget);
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
    pipeline::MeasureOutcome out;
    try {
      out = task.get();
    } catch (const core::Error&) {
      if (stop.stopped()) call.stopped();
      throw;
    }
    if (stop.stopped()) call.stopped();
    const double compute_done = since(call.t0);
    // Provenance names what the user gave, not the spool.
    io::Header& h = out.catalogue.header();
    if (image.upload) h.set("IMAGE", image.display_name, "measured image");
    if (req.renoise == pipeline::RenoiseMode::kNoiseImage && call.inputs.back().upload)
      h.set("NOISEIMG", call.inputs.back().display_name, "renoising noise image");
    for (const auto& w : out.warnings) call.log(v1::LOG_LEVEL_WARNING, call.scrub(w));

    // ---- schema
    io::Table subset;
    const io::Table& table = select_columns(out.catalogue, output.columns(), subset);
    const std::size_t rows = table.num_rows();
    {
      v1::MeasureEvent e = call.event();
      auto* schema = e.mutable_schema();
      schema->set_name("catalog");
      schema->set_total_rows(static_cast<std::int64_t>(rows));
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
      if (!call.write(e)) call.stopped();
    }

    // ---- the catalogue: file on the server, file bytes, or columnar batches
    const auto tw = Clock::now();
    const bool ecsv_out = format == v1::OUTPUT_FORMAT_ECSV ||
                          (format != v1::OUTPUT_FORMAT_FITS && server_output.size() > 5 &&
                           server_output.substr(server_output.size() - 5) == ".ecsv");
    auto write_table = [&](const std::string& path, bool overwrite) {
      if (ecsv_out) {
        io::write_ecsv(path, table, overwrite);
      } else {
        io::TableWriteOptions wo;
        wo.overwrite = overwrite;
        io::write_fits_table(path, table, wo);
      }
    };
    std::int64_t chunk = env_.limits.chunk_bytes;
    if (!server_output.empty()) {
      write_table(server_output, output.overwrite());
    } else if (format == v1::OUTPUT_FORMAT_FITS || format == v1::OUTPUT_FORMAT_ECSV) {
      const fs::path tmp = env_.spool_dir / ("." + random_id() + (ecsv_out ? ".ecsv" : ".fits"));
      struct Remove {
        fs::path p;
        ~Remove() {
          std::error_code ec;
          fs::remove(p, ec);
        }
      } remove_tmp{tmp};
      write_table(tmp.string(), true);
      std::ifstream in(tmp, std::ios::binary);
      if (!in) fail(ErrorCode::kInternal, "cannot read back the catalogue written to " + tmp.string());
      const std::int64_t total = static_cast<std::int64_t>(fs::file_size(tmp));
      const std::string suggested =
          fs::path(pipeline::default_catalogue_path(file_base(image.display_name), ecsv_out ? ".ecsv" : ".fits")).filename().string();
      core::Sha256 sha;
      std::int64_t offset = 0;
      std::string buf(static_cast<std::size_t>(chunk), '\0');
      do {
        in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
        const std::size_t n = static_cast<std::size_t>(in.gcount());
        sha.update(buf.data(), n);
        v1::MeasureEvent e = call.event();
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
        if (!call.write(e)) call.stopped();
      } while (offset < total);
    } else {
      const bool raw = output.raw_columns();
      std::int64_t target = output.batch_bytes() > 0 ? std::min<std::int64_t>(output.batch_bytes(), chunk) : chunk;
      target = std::min<std::int64_t>(target, env_.limits.max_message_bytes / 2);
      std::size_t row_bytes = 0;
      for (const auto& c : table.columns()) row_bytes += encoded_bytes(c.data, raw);
      const std::size_t overhead = 64 + 16 * table.columns().size();
      const std::size_t per_batch =
          std::max<std::size_t>(1, (static_cast<std::size_t>(target) > overhead ? static_cast<std::size_t>(target) - overhead : 1) /
                                       std::max<std::size_t>(1, row_bytes));
      auto last_progress = Clock::now();
      for (std::size_t first = 0; first < rows; first += per_batch) {
        if (stop.stopped()) call.stopped();
        const std::size_t n = std::min(per_batch, rows - first);
        v1::MeasureEvent e = call.event();
        auto* b = e.mutable_batch();
        b->set_name("catalog");
        b->set_first_row(static_cast<std::int64_t>(first));
        b->set_n_rows(static_cast<std::int32_t>(n));
        for (const auto& c : table.columns()) fill_column(c.data, first, n, raw, b->add_columns());
        if (!call.write(e)) call.stopped();
        if (Clock::now() - last_progress >= std::chrono::milliseconds(500)) {
          call.progress("stream", static_cast<std::int64_t>(first + n), static_cast<std::int64_t>(rows),
                        static_cast<std::int64_t>(first + n));
          last_progress = Clock::now();
        }
      }
    }
    const double write_s = since(tw);

    // ---- summary
    v1::MeasureEvent e = call.event();
    auto* s = e.mutable_summary();
    s->set_request_id(request->request_id());
    s->set_nx(out.nx);
    s->set_ny(out.ny);
    s->set_detections(static_cast<std::int64_t>(out.process.detections));
    s->set_w_positive(static_cast<std::int64_t>(out.process.w_positive));
    s->set_g1(out.shear.g1);
    s->set_g2(out.shear.g2);
    s->set_sum_w(out.shear.sum_w);
    s->set_sum_we1(out.shear.sum_we1);
    s->set_sum_we2(out.shear.sum_we2);
    s->set_sum_r11(out.shear.sum_r11);
    s->set_sum_r22(out.shear.sum_r22);
    s->set_sigma0(out.estimator.sigmas.sigma0);
    s->set_pixel_scale(out.observation.pixel_scale);
    s->set_pixel_scale_source(out.observation.pixel_scale_source);
    s->set_noise_variance(out.observation.noise_variance);
    s->set_noise_variance_source(out.observation.noise_variance_source);
    s->set_renoising(fpfs::to_string(out.process.renoising));
    s->set_psf_description(call.scrub(out.psf_description));
    s->set_settings_sha256(config::settings_sha256(req.settings));
    s->set_threads(out.process.threads);
    auto* t = s->mutable_timings();
    t->set_queued_s(slot ? slot.queued_seconds() : 0);
    t->set_read_s(out.read_seconds);
    t->set_setup_s(out.setup_seconds);
    t->set_compute_s(out.process.total_seconds);
    t->set_write_s(write_s);
    t->set_total_s(since(call.t0));
    (void)compute_done;
    s->set_memory_estimate_bytes(memory.total());
    s->set_server_output_path(server_output);
    for (const auto& w : out.warnings) s->add_warnings(call.scrub(w));
    if (!call.write(e)) call.stopped();
    if (env_.logger)
      env_.logger->info("[{}] MeasureImage {}: {} rows, {:.3f} s", rid, image.display_name, rows, since(call.t0));
    return grpc::Status::OK;
  } catch (const core::Error& e) {
    if (stop.stopped()) {
      if (auto err = stop.stop_error()) {
        if (env_.logger) env_.logger->info("[{}] MeasureImage stopped: {}", rid, err->what());
        return to_grpc_status(*err);
      }
    }
    const std::string message = call.scrub(e.what());
    if (env_.logger) env_.logger->warn("[{}] MeasureImage failed: {}", rid, e.what());
    return to_grpc_status(core::Error(e.code(), message));
  } catch (const std::bad_alloc&) {
    return to_grpc_status(core::Error(ErrorCode::kResourceExhausted, "MeasureImage: out of memory"));
  } catch (const std::exception& e) {
    if (env_.logger) env_.logger->error("[{}] MeasureImage: {}", rid, e.what());
    return to_grpc_status(core::Error(ErrorCode::kInternal, std::string("MeasureImage: ") + e.what()));
  }
}

}  // namespace anacal::server
