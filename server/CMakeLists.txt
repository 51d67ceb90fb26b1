# The anacald daemon (service issue). The status mapping lives here: core errors -> gRPC codes.
add_library(anacal_server_status STATIC status_mapping.cpp)
target_include_directories(anacal_server_status PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(anacal_server_status PUBLIC anacal::common gRPC::grpc++ spdlog::spdlog)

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

# grpc.health.v1 C++ stubs (from Debian's grpc-proto) for clients and tests that probe health.
set(health_proto /usr/share/grpc-proto/grpc/health/v1/health.proto)
set(health_gen "${PROJECT_BINARY_DIR}/generated/health")
file(MAKE_DIRECTORY "${health_gen}")
add_custom_command(
  OUTPUT "${health_gen}/grpc/health/v1/health.pb.cc" "${health_gen}/grpc/health/v1/health.pb.h"
         "${health_gen}/grpc/health/v1/health.grpc.pb.cc" "${health_gen}/grpc/health/v1/health.grpc.pb.h"
  COMMAND protobuf::protoc -I /usr/share/grpc-proto --cpp_out "${health_gen}" --grpc_out "${health_gen}"
          --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} "${health_proto}"
  DEPENDS "${health_proto}"
  COMMENT "protoc grpc/health/v1/health.proto")
add_library(anacal_health_proto STATIC "${health_gen}/grpc/health/v1/health.pb.cc"
  "${health_gen}/grpc/health/v1/health.grpc.pb.cc")
target_include_directories(anacal_health_proto PUBLIC "${health_gen}")
target_link_libraries(anacal_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_compile_options(anacal_health_proto PRIVATE -w)

# The one v1::MeasureImageRequest -> pipeline::MeasureRequest conversion (MeasureImage and jobs).
add_library(anacal_measure_request STATIC services/measure_request.cpp)
target_include_directories(anacal_measure_request PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_measure_request PUBLIC anacal_server_runtime anacal_proto anacal::pipeline anacal::io
  anacal::config PRIVATE yaml-cpp)

# SimulationService, FitService and JobService (server/services/{simulation,fit,job}_service.*),
# with the proto <-> core conversions and the mockable core interfaces they share.
add_library(anacal_service_sim_fit_jobs STATIC services/simulation_service.cpp services/fit_service.cpp
  services/job_service.cpp services/job_journal.cpp services/proto_convert.cpp services/file_stream.cpp services/service_cores.cpp)
target_include_directories(anacal_service_sim_fit_jobs PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_service_sim_fit_jobs PUBLIC anacal_measure_request anacal_server_runtime anacal_proto anacal::pipeline
  anacal::fit anacal::cov anacal::io anacal::config)
target_link_libraries(anacal_daemon PUBLIC anacal_service_sim_fit_jobs)

# MeasurementService (server/services/measurement_service.*): uploads and the streamed measurement.
add_library(anacal_server_measure STATIC services/measurement_service.cpp services/upload_receiver.cpp
  services/upload_spool.cpp)
target_include_directories(anacal_server_measure PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_server_measure PUBLIC anacal_measure_request anacal_server_runtime anacal_proto
  anacal::pipeline anacal::io anacal::config)
target_link_libraries(anacal_daemon PUBLIC anacal_server_measure)

# ValidationService (server/services/validation_service.*): one validation unit per call; the
# config <-> proto conversion (validation_convert.*) is shared with the CLI's remote driver.
add_library(anacal_validation_convert STATIC services/validation_convert.cpp)
target_include_directories(anacal_validation_convert PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/services")
target_link_libraries(anacal_validation_convert PUBLIC anacal_proto anacal::validation anacal::cluster_validation)
add_library(anacal_service_validation STATIC services/validation_service.cpp)
target_link_libraries(anacal_service_validation PUBLIC anacal_validation_convert anacal_server_runtime)
target_link_libraries(anacal_daemon PUBLIC anacal_service_validation)
