# The anacald daemon (service issue). The status mapping lives here: core errors -> gRPC codes.
add_library(anacal_server_status STATIC status_mapping.cpp)
target_include_directories(anacal_server_status PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(anacal_server_status PUBLIC anacal::common gRPC::grpc++)

# What every service shares: limits, path policy, admission control, the call -> stop-token bridge.
add_library(anacal_server_runtime STATIC runtime/admission.cpp runtime/call_stop.cpp runtime/path_policy.cpp)
target_include_directories(anacal_server_runtime PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/runtime")
target_link_libraries(anacal_server_runtime PUBLIC anacal_server_status anacal::config spdlog::spdlog gRPC::grpc++)
