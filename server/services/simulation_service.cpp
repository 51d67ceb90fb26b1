#include "simulation_service.h"

#include <charconv>
#include <chrono>
#include <random>

#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "call_stop.h"
#include "file_stream.h"
#include "proto_convert.h"
#include "status_mapping.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
namespace fs = std::filesystem;

v1::HeaderCard to_proto(const io::HeaderCard& card) {
  v1::HeaderCard out;
  out.set_key(card.key);
  out.set_comment(card.comment);
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          out.set_value(v ? "true" : "false");
          out.set_kind(v1::HeaderCard::KIND_BOOL);
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          out.set_value(std::to_string(v));
          out.set_kind(v1::HeaderCard::KIND_INT);
        } else if constexpr (std::is_same_v<T, double>) {
          char buf[64];
          const auto r = std::to_chars(buf, buf + sizeof buf, v);
          out.set_value(std::string(buf, r.ptr));
          out.set_kind(v1::HeaderCard::KIND_DOUBLE);
        } else {
          out.set_value(v);
          out.set_kind(v1::HeaderCard::KIND_STRING);
        }
      },
      card.value);
  return out;
}

// Removes a directory tree when it goes out of scope (the streamed temporaries).
struct RemoveOnExit {
  fs::path path;
  ~RemoveOnExit() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
};

std::string unique_name(const std::string& prefix) {
  static std::atomic<std::uint64_t> counter{0};
  std::random_device rd;
  return prefix + std::to_string(rd()) + "-" + std::to_string(counter++);
}

}  // namespace

SimulationServiceImpl::SimulationServiceImpl(const ServiceEnv& env, std::shared_ptr<SimulationCore> core)
    : env_(env), core_(std::move(core)) {}

std::string checked_stem(const std::string& stem, const std::string& fallback) {
  if (stem.empty()) return fallback;
  if (stem.find('/') != std::string::npos || stem.find("..") != std::string::npos || stem.find('\0') != std::string::npos)
    core::fail(ErrorCode::kInvalidArgument, "output_stem: '" + stem + "' must be a plain file name stem");
  return stem;
}

pipeline::SimulationPaths simulation_paths(const pipeline::SimulationRequest& r, const fs::path& dir, const std::string& stem,
                                           bool overwrite) {
  pipeline::SimulationPaths p;
  p.image = (dir / (stem + ".fits")).string();
  if (r.noise_image) p.noise_image = (dir / (stem + "_noise.fits")).string();
  if (r.truth) p.truth = (dir / (stem + "_truth.fits")).string();
  if (r.psf_image) p.psf = (dir / (stem + "_psf.fits")).string();
  p.overwrite = overwrite;
  return p;
}

v1::SimulateSummary simulation_summary(const pipeline::SimulationResult& r) {
  v1::SimulateSummary s;
  s.set_sources(r.sources);
  s.set_rendered(r.rendered);
  s.set_in_field(r.in_field);
  s.set_lensing_s(r.lensing_seconds);
  s.set_render_s(r.render_seconds);
  s.set_noise_s(r.noise_seconds);
  s.mutable_timings()->set_compute_s(r.total_seconds);
  for (const auto& card : r.header.cards()) *s.add_header() = to_proto(card);
  return s;
}

grpc::Status SimulationServiceImpl::SimulateField(grpc::ServerContext* context, const v1::SimulateFieldRequest* request,
                                                  grpc::ServerWriter<v1::SimulateEvent>* writer) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return core::seconds_since(t0); };
  CallStop stop(context, env_.shutdown);
  auto send = [&](v1::SimulateEvent& e) {
    e.set_request_id(request->request_id());
    if (!writer->Write(e)) {
      stop.write_failed();
      return false;
    }
    return true;
  };
  auto progress = [&](const std::string& stage, std::int64_t done, std::int64_t total) {
    v1::SimulateEvent e;
    auto* p = e.mutable_progress();
    p->set_stage(stage);
    p->set_done(done);
    p->set_total(total);
    p->set_elapsed_s(elapsed());
    p->set_eta_s(-1);
    return send(e);
  };
  try {
    pipeline::SimulationRequest req = simulation_request(*request, env_);
    req.stop = stop.token();
    const auto& out = request->output();
    if (out.format() != v1::OUTPUT_FORMAT_UNSPECIFIED && out.format() != v1::OUTPUT_FORMAT_FITS)
      core::fail(ErrorCode::kInvalidArgument, "output.format: simulations are FITS files only");
    const std::string stem = checked_stem(request->output_stem(), "simulation");
    // Outputs on the server: checked before any work, like the CLI's --overwrite rule.
    std::optional<pipeline::SimulationPaths> server_paths;
    if (!out.server_output_path().empty()) {
      server_paths = simulation_paths(req, env_.paths.output_directory(out.server_output_path()), stem, out.overwrite());
      pipeline::check_simulation_outputs(*server_paths);
    }
    Admission::Slot slot;
    if (env_.admission) {
      if (!progress("queued", 0, 0)) throw core::Error(ErrorCode::kCancelled, "client gone");
      slot = env_.admission->acquire(stop.token(), context->deadline());
      if (req.threads <= 0 || req.threads > slot.threads()) req.threads = slot.threads();
    }
    const double queued = elapsed();
    if (!progress("simulate", 0, 1)) throw core::Error(ErrorCode::kCancelled, "client gone");
    const pipeline::SimulationResult result = core_->simulate(req);
    if (stop.stopped()) throw core::Error(ErrorCode::kCancelled, "stopped");
    v1::SimulateSummary summary = simulation_summary(result);
    summary.set_request_id(request->request_id());
    if (!progress("write", 0, 1)) throw core::Error(ErrorCode::kCancelled, "client gone");
    const double t_write = elapsed();
    if (server_paths) {
      for (const auto& p : core_->write(result, *server_paths)) summary.add_server_paths(p);
    } else {
      RemoveOnExit tmp{env_.spool_dir / unique_name("simulate-")};
      fs::create_directories(tmp.path);
      const auto paths = simulation_paths(req, tmp.path, stem, false);
      core_->write(result, paths);
      const std::pair<const std::string*, const char*> parts[] = {
          {&paths.image, "image"}, {&paths.noise_image, "noise_image"}, {&paths.truth, "truth"}, {&paths.psf, "psf"}};
      for (const auto& [path, name] : parts) {
        if (path->empty() || !fs::exists(*path)) continue;
        const bool ok = stream_file(
            *path, name, fs::path(*path).filename().string(), static_cast<std::size_t>(env_.limits.chunk_bytes),
            [&](const v1::FileChunk& chunk) {
              v1::SimulateEvent e;
              *e.mutable_file() = chunk;
              return send(e);
            },
            stop.token());
        if (!ok) throw core::Error(ErrorCode::kCancelled, "streaming stopped");
      }
    }
    auto* t = summary.mutable_timings();
    t->set_queued_s(queued);
    t->set_write_s(elapsed() - t_write);
    t->set_total_s(elapsed());
    v1::SimulateEvent e;
    *e.mutable_summary() = summary;
    if (!send(e)) throw core::Error(ErrorCode::kCancelled, "client gone");
    if (env_.logger)
      env_.logger->info("SimulateField {}: {} sources, {:.2f} s", request->request_id(), result.sources, elapsed());
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception(env_.logger, stop, "SimulateField " + request->request_id(), "SimulateField");
  }
}

}  // namespace anacal::server
