# The Python client package anacal_client: hand-written sources plus stubs generated at build time
# with Debian's protoc and grpc_python_plugin (never python3-grpc-tools, which is 2018's 1.14).
# One staging step serves both the build tree (PYTHONPATH=${build}/python) and the wheel
# (pip wheel ${build}/python). Generated files never enter the source tree.
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin PATHS /usr/bin REQUIRED)
set(ANACAL_GRPC_PROTO_DIR /usr/share/grpc-proto CACHE PATH "Debian grpc-proto (health, reflection)")

set(ANACAL_PYTHON_DIR "${PROJECT_BINARY_DIR}/python" CACHE INTERNAL "staged anacal_client project")
file(GLOB_RECURSE client_sources CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/anacal_client/*.py" "${CMAKE_CURRENT_SOURCE_DIR}/anacal_client/py.typed")
file(GLOB anacal_protos CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/proto/anacal/v1/*.proto")
set(stamp "${CMAKE_CURRENT_BINARY_DIR}/python_stubs.stamp")

add_custom_command(
  OUTPUT "${stamp}"
  COMMAND "${CMAKE_COMMAND}"
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DPROTO_DIR=${PROJECT_SOURCE_DIR}/proto
          -DGRPC_PROTO_DIR=${ANACAL_GRPC_PROTO_DIR}
          -DSTAGE_DIR=${CMAKE_CURRENT_BINARY_DIR}/proto_stage
          -DOUT_DIR=${ANACAL_PYTHON_DIR}
          -DPROTOC=$<TARGET_FILE:protobuf::protoc>
          -DGRPC_PYTHON_PLUGIN=${GRPC_PYTHON_PLUGIN}
          -DVERSION=${PROJECT_VERSION}
          -P "${CMAKE_CURRENT_SOURCE_DIR}/stage_package.cmake"
  COMMAND "${CMAKE_COMMAND}" -E touch "${stamp}"
  DEPENDS ${client_sources} ${anacal_protos} "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml"
          "${CMAKE_CURRENT_SOURCE_DIR}/README.md" "${CMAKE_CURRENT_SOURCE_DIR}/stage_package.cmake"
  COMMENT "Staging the anacal_client Python package (protoc + grpc_python_plugin)"
  VERBATIM)
add_custom_target(python_stubs ALL DEPENDS "${stamp}")
