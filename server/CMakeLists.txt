# The anacald daemon (service issue). The status mapping lives here: core errors -> gRPC codes.
add_library(anacal_server_status STATIC status_mapping.cpp)
target_include_directories(anacal_server_status PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(anacal_server_status PUBLIC anacal::core gRPC::grpc++ spdlog::spdlog)

# What every service shares: limits, path policy, admission control, the call -> stop-token bridge.
add_library(anacal_server_runtime STATIC runtime/admission.cpp runtime/call_stop.cpp runtime/path_policy.cpp
  runtime/client_identity.cpp runtime/memory_budget.cpp runtime/stream_guard.cpp)
target_include_directories(anacal_server_runtime PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/runtime")
target_link_libraries(anacal_server_runtime PUBLIC anacal_server_status anacal_proto anacal::config spdlog::spdlog gRPC::grpc++)

# InfoService (server/services/info_service.*).
add_library(anacal_service_info STATIC services/info_service.cpp)
target_include_directories(anacal_service_info PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_service_info PUBLIC anacal_server_runtime anacal_proto anacal::config anacal::io
  anacal::cosmology anacal::halo PRIVATE yaml-cpp)

# The anacald daemon (server/daemon/): config layering, auth, logging, life cycle. The services it
# serves are linked into anacal_daemon and listed in daemon/services.cpp, one line each.
add_library(anacal_daemon STATIC daemon/daemon_config.cpp daemon/auth.cpp daemon/logging.cpp daemon/request_log.cpp
  daemon/services.cpp daemon/service_catalog.cpp daemon/daemon.cpp)
target_include_directories(anacal_daemon PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/daemon")
target_link_libraries(anacal_daemon PUBLIC anacal_server_runtime anacal_proto anacal_service_info anacal::config
  anacal::psf anacal::fpfs anacal::io gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog CLI11::CLI11
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json)
add_executable(anacald daemon/main.cpp)
target_link_libraries(anacald PRIVATE anacal_daemon)
install(TARGETS anacald RUNTIME DESTINATION bin)


# The one v1::MeasureImageRequest -> pipeline::MeasureRequest conversion (MeasureImage and jobs).
add_library(anacal_measure_request STATIC services/measure_request.cpp)
target_include_directories(anacal_measure_request PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_measure_request PUBLIC anacal_server_runtime anacal_proto anacal::proto_convert
  anacal::pipeline anacal::io anacal::config)

# Files and in-memory file bytes as FileChunk streams (SimulationService's outputs, MeasureImage's
# catalogue).
add_library(anacal_file_stream STATIC services/file_stream.cpp)
target_include_directories(anacal_file_stream PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_file_stream PUBLIC anacal_proto anacal::core)

# SimulationService, FitService and JobService (server/services/{simulation,fit,job}_service.*),
# with the proto <-> core conversions and the mockable core interfaces they share.
add_library(anacal_service_sim_fit_jobs STATIC services/simulation_service.cpp services/fit_service.cpp
  services/job_service.cpp services/job_journal.cpp services/proto_convert.cpp services/service_cores.cpp)
target_include_directories(anacal_service_sim_fit_jobs PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_service_sim_fit_jobs PUBLIC anacal_file_stream anacal_measure_request anacal_server_runtime anacal_proto anacal::pipeline
  anacal::fit anacal::cov anacal::io anacal::config)
target_link_libraries(anacal_daemon PUBLIC anacal_service_sim_fit_jobs)

# MeasurementService (server/services/measurement_service.*): uploads and the streamed measurement.
add_library(anacal_server_measure STATIC services/measurement_service.cpp services/measure_run.cpp
  services/catalogue_stream.cpp services/upload_receiver.cpp services/upload_spool.cpp)
target_include_directories(anacal_server_measure PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_server_measure PUBLIC anacal_file_stream anacal_measure_request anacal_server_runtime anacal_proto
  anacal::pipeline anacal::io anacal::config)
target_link_libraries(anacal_daemon PUBLIC anacal_server_measure)

# ValidationService (server/services/validation_service.*): one validation unit per call, with
# proto/convert's config <-> proto conversion (shared with the CLI's remote driver).
add_library(anacal_service_validation STATIC services/validation_service.cpp)
target_include_directories(anacal_service_validation PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_service_validation PUBLIC anacal::proto_convert anacal_server_runtime)
target_link_libraries(anacal_daemon PUBLIC anacal_service_validation)
