#pragma once
// anacal.v1.MeasurementService: chunked uploads into the spool and the FPFS measurement streamed
// back (daemon contract "Catalogue streaming"). The request becomes a core request through
// prepare_measure() (measure_request.h, shared with measure jobs: uploads or confined server
// paths, typed settings); the handler takes an admission slot, runs the MeasurementCore with the
// call's stop token, gives the slot back, and streams the catalogue (a client that stops reading
// for limits.stream_stall_s is cancelled). Errors go through to_grpc_status().
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "anacal/pipeline/measure.h"
#include "anacal/v1/measure.grpc.pb.h"
#include "measure_request.h"
#include "service_env.h"

namespace anacal::server {

// The work behind MeasureImage; tests replace it with a gMock.
class MeasurementCore {
 public:
  virtual ~MeasurementCore() = default;
  virtual pipeline::MeasureOutcome measure(const pipeline::MeasureRequest& request) = 0;
  // Before any work: the peak memory (pipeline::estimate_measure_memory reads only the header).
  virtual pipeline::MemoryEstimate estimate(const pipeline::MeasureRequest& request) = 0;
};

// pipeline::measure_image(): what `anacal-cli measure --local` runs.
std::shared_ptr<MeasurementCore> real_measurement_core();

// Finished uploads in env.spool_dir: `<id>.fits`, written as `.<id>.part` and renamed when the
// size and SHA-256 check out. An entry removes its file when the last user lets go, so a
// DeleteUpload or expiry during a measurement never pulls the file from under it.
class UploadSpool {
 public:
  struct Entry {
    std::string id, file_name;
    std::filesystem::path path;
    std::int64_t bytes = 0;
    std::string sha256;
    std::chrono::steady_clock::time_point expires;
    std::shared_ptr<std::atomic<std::int64_t>> spool_bytes;  // given back on destruction
    ~Entry();
  };

  UploadSpool(std::filesystem::path dir, std::int64_t max_bytes, double ttl_s);
  // Reserves `bytes` of spool space for an upload in progress (kResourceExhausted when full).
  void reserve(std::int64_t bytes);
  void unreserve(std::int64_t bytes);
  std::shared_ptr<Entry> add(std::string id, std::string file_name, std::filesystem::path path, std::int64_t bytes,
                             std::string sha256);  // takes over a reservation of `bytes`
  std::shared_ptr<Entry> find(const std::string& id);  // kNotFound naming the id (expired ones too)
  bool remove(const std::string& id);
  std::size_t expire();  // drops expired entries; returns how many
  std::int64_t bytes_held() const { return bytes_->load(); }
  std::size_t size() const;
  const std::filesystem::path& dir() const { return dir_; }
  double ttl_s() const { return ttl_s_; }

 private:
  std::filesystem::path dir_;
  std::int64_t max_bytes_;
  double ttl_s_;
  // Shared with the entries, which give their bytes back when they go.
  std::shared_ptr<std::atomic<std::int64_t>> bytes_ = std::make_shared<std::atomic<std::int64_t>>(0);
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Entry>> entries_;
};

class MeasurementServiceImpl final : public v1::MeasurementService::Service {
 public:
  explicit MeasurementServiceImpl(const ServiceEnv& env, std::shared_ptr<MeasurementCore> core = real_measurement_core());

  grpc::Status UploadImage(grpc::ServerContext* context, grpc::ServerReader<v1::UploadImageRequest>* reader,
                           v1::UploadImageResponse* response) override;
  grpc::Status DeleteUpload(grpc::ServerContext* context, const v1::DeleteUploadRequest* request,
                            v1::DeleteUploadResponse* response) override;
  grpc::Status MeasureImage(grpc::ServerContext* context, const v1::MeasureImageRequest* request,
                            grpc::ServerWriter<v1::MeasureEvent>* writer) override;

  UploadSpool& spool() { return spool_; }

 private:
  const ServiceEnv& env_;
  std::shared_ptr<MeasurementCore> core_;
  UploadSpool spool_;
};

}  // namespace anacal::server
