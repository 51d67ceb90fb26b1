#pragma once
// anacal.v1.MeasurementService: chunked uploads into the spool and the FPFS measurement streamed
// back (daemon contract "Catalogue streaming"). MeasureImage is the steps, each in its own unit:
// prepare_measure() (measure_request.h, shared with measure jobs: uploads or confined server
// paths, typed settings) -> budget_measure() / dry_run_summary() -> run_admitted() (measure_run.h:
// an admission slot, the MeasurementCore with the call's stop token, progress) ->
// stream_catalogue() (catalogue_stream.h: schema, then the FITS/ECSV bytes built in memory or
// columnar batches; a client that stops reading for limits.stream_stall_s is cancelled) -> the
// summary. Errors go through status_of_current_exception().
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
#include "measure_run.h"  // MeasurementCore
#include "service_env.h"
#include "upload_spool.h"

namespace anacal::server {

// pipeline::measure_image(): what `anacal-cli measure --local` runs.
std::shared_ptr<MeasurementCore> real_measurement_core();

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
