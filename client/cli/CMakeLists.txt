file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
# exit_codes.cpp goes into anacal_cli_remote (below): the gRPC code table ends in exit_code_for().
list(REMOVE_ITEM cli_sources "${CMAKE_CURRENT_SOURCE_DIR}/exit_codes.cpp")
add_executable(anacal-cli ${cli_sources})
target_link_libraries(anacal-cli PRIVATE anacal::io anacal::psf anacal::config anacal::pipeline CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog gRPC::grpc++ protobuf::libprotobuf)
target_link_libraries(anacal-cli PRIVATE anacal::cosmology anacal::lensing)
target_link_libraries(anacal-cli PRIVATE anacal::analysis)
target_link_libraries(anacal-cli PRIVATE anacal::sim anacal::render anacal::wcs)
target_link_libraries(anacal-cli PRIVATE anacal::halo)
target_link_libraries(anacal-cli PRIVATE anacal::fit)
target_link_libraries(anacal-cli PRIVATE anacal::cov)
target_link_libraries(anacal-cli PRIVATE anacal::validation)
install(TARGETS anacal-cli RUNTIME DESTINATION bin)

# The shared remote layer (client/cli/remote: target, channel, call contexts, Ctrl-C, progress,
# gRPC code -> exit code); `anacal-cli health` uses proto/'s grpc.health.v1 stubs.
file(GLOB cli_remote_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/remote/*.cpp")
add_library(anacal_cli_remote STATIC ${cli_remote_sources} "${CMAKE_CURRENT_SOURCE_DIR}/exit_codes.cpp")
target_link_libraries(anacal-cli PRIVATE anacal_health_proto)
target_include_directories(anacal_cli_remote PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(anacal_cli_remote PUBLIC anacal::proto anacal::core anacal::io anacal::config CLI11::CLI11 gRPC::grpc++
  PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(anacal-cli PRIVATE anacal_cli_remote)

# The remote driver of `validate` (validate_remote.*): validation units sharded over anacald servers.
add_library(anacal_cli_validate_remote STATIC validate_remote.cpp)
target_link_libraries(anacal_cli_validate_remote PUBLIC anacal_cli_remote anacal::proto_convert anacal::validation)
target_link_libraries(anacal-cli PRIVATE anacal_cli_validate_remote)
