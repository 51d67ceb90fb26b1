# anacal.v1 API: C++ messages and gRPC stubs generated at build time with Debian's protoc and
# grpc_cpp_plugin (with gMock stubs for handler tests). Only server/ and client/ link this.
file(GLOB ANACAL_PROTOS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/anacal/v1/*.proto")
set(gen "${PROJECT_BINARY_DIR}/generated/proto")
file(MAKE_DIRECTORY "${gen}")
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
set(generated)
foreach(proto ${ANACAL_PROTOS})
  get_filename_component(stem "${proto}" NAME_WE)
  set(out "${gen}/anacal/v1/${stem}")
  list(APPEND generated "${out}.pb.cc" "${out}.grpc.pb.cc")
  add_custom_command(
    OUTPUT "${out}.pb.cc" "${out}.pb.h" "${out}.grpc.pb.cc" "${out}.grpc.pb.h" "${out}_mock.grpc.pb.h"
    COMMAND protobuf::protoc -I "${CMAKE_CURRENT_SOURCE_DIR}" --cpp_out "${gen}"
            --grpc_out=generate_mock_code=true:${gen} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
            "${proto}"
    DEPENDS "${proto}" ${ANACAL_PROTOS}
    COMMENT "protoc ${stem}.proto")
endforeach()
add_library(anacal_proto STATIC ${generated})
add_library(anacal::proto ALIAS anacal_proto)
# Hand-written helpers for the generated types (proto/include) beside the generated headers.
target_include_directories(anacal_proto PUBLIC "${gen}" "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(anacal_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to keep warning-free.
target_compile_options(anacal_proto PRIVATE -w)

# grpc.health.v1 C++ stubs (from Debian's grpc-proto), generated once for the daemon, the CLI and tests.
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

# proto <-> core conversions shared by client and server (proto/convert): to/from pairs, so the
# two sides cannot drift (round trips in tests/proto/convert).
file(GLOB proto_convert_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/convert/src/*.cpp")
add_library(anacal_proto_convert STATIC ${proto_convert_sources})
add_library(anacal::proto_convert ALIAS anacal_proto_convert)
target_include_directories(anacal_proto_convert PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/convert/include")
target_link_libraries(anacal_proto_convert PUBLIC anacal_proto anacal::config anacal::pipeline anacal::fit anacal::cov anacal::analysis
  anacal::validation)
