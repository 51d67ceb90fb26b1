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
