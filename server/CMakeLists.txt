# The anacald daemon (service issue). The status mapping lives here: core errors -> gRPC codes.
add_library(anacal_server_status STATIC status_mapping.cpp)
target_include_directories(anacal_server_status PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(anacal_server_status PUBLIC anacal::common gRPC::grpc++)
