file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
# exit_codes.cpp goes into anacal_cli_remote (below): the gRPC code table ends in exit_code_for().
list(REMOVE_ITEM cli_sources "${CMAKE_CURRENT_SOURCE_DIR}/exit_codes.cpp")
add_executable(anacal-cli ${cli_sources})
target_link_libraries(anacal-cli PRIVATE anacal::io anacal::psf anacal::config anacal::pipeline CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog gRPC::grpc++ protobuf::libprotobuf)
target_link_libraries(anacal-cli PRIVATE anacal::cosmology anacal::lensing)
target_link_libraries(anacal-cli PRIVATE anacal::analysis)
target_link_libraries(anacal-cli PRIVATE anacal::sim anacal::render)
target_link_libraries(anacal-cli PRIVATE anacal::halo)
target_link_libraries(anacal-cli PRIVATE anacal::fit)
target_link_libraries(anacal-cli PRIVATE anacal::cov)
target_link_libraries(anacal-cli PRIVATE anacal::validation)
target_link_libraries(anacal-cli PRIVATE anacal::cluster_validation)
install(TARGETS anacal-cli RUNTIME DESTINATION bin)

# The shared remote layer (client/cli/remote: target, channel, call contexts, Ctrl-C, progress,
# gRPC code -> exit code) and the grpc.health.v1 stubs for `anacal-cli health`.
set(cli_health_gen "${CMAKE_CURRENT_BINARY_DIR}/generated")
file(MAKE_DIRECTORY "${cli_health_gen}")
add_custom_command(
  OUTPUT "${cli_health_gen}/grpc/health/v1/health.pb.cc" "${cli_health_gen}/grpc/health/v1/health.pb.h"
         "${cli_health_gen}/grpc/health/v1/health.grpc.pb.cc" "${cli_health_gen}/grpc/health/v1/health.grpc.pb.h"
  COMMAND protobuf::protoc -I /usr/share/grpc-proto --cpp_out "${cli_health_gen}" --grpc_out "${cli_health_gen}"
          --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} grpc/health/v1/health.proto
  DEPENDS /usr/share/grpc-proto/grpc/health/v1/health.proto
  COMMENT "protoc grpc/health/v1/health.proto (client)")
file(GLOB cli_remote_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/remote/*.cpp")
add_library(anacal_cli_remote STATIC ${cli_remote_sources} "${CMAKE_CURRENT_SOURCE_DIR}/exit_codes.cpp")
# The health stubs go into the executable only, so tests linking both anacal_cli_remote and the
# server's health stubs never register health.proto twice.
target_sources(anacal-cli PRIVATE
  "${cli_health_gen}/grpc/health/v1/health.pb.cc" "${cli_health_gen}/grpc/health/v1/health.grpc.pb.cc")
target_include_directories(anacal-cli PRIVATE "${cli_health_gen}")
set_source_files_properties("${cli_health_gen}/grpc/health/v1/health.pb.cc"
  "${cli_health_gen}/grpc/health/v1/health.grpc.pb.cc" PROPERTIES COMPILE_OPTIONS "-w")
target_include_directories(anacal_cli_remote PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(anacal_cli_remote PUBLIC anacal::proto anacal::common anacal::io anacal::config CLI11::CLI11 gRPC::grpc++
  PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(anacal-cli PRIVATE anacal_cli_remote)

# The remote driver of `validate` (validate_remote.*): validation units sharded over anacald servers.
add_library(anacal_cli_validate_remote STATIC validate_remote.cpp)
target_link_libraries(anacal_cli_validate_remote PUBLIC anacal_cli_remote anacal_validation_convert anacal::validation
  anacal::cluster_validation)
target_link_libraries(anacal-cli PRIVATE anacal_cli_validate_remote)
