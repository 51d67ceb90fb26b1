file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(anacal-cli ${cli_sources})
target_link_libraries(anacal-cli PRIVATE anacal::io anacal::psf anacal::config anacal::pipeline CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog gRPC::grpc++ protobuf::libprotobuf)
target_link_libraries(anacal-cli PRIVATE anacal::cosmology anacal::lensing)
target_link_libraries(anacal-cli PRIVATE anacal::analysis)
target_link_libraries(anacal-cli PRIVATE anacal::sim anacal::render)
target_link_libraries(anacal-cli PRIVATE anacal::halo)
install(TARGETS anacal-cli RUNTIME DESTINATION bin)
