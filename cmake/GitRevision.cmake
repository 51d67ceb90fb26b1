# Writes build/generated/anacal/core/build_info.h at every build; the file only changes (and only
# triggers recompilation) when the git revision does.
set(ANACAL_GENERATED_DIR "${PROJECT_BINARY_DIR}/generated")
file(MAKE_DIRECTORY "${ANACAL_GENERATED_DIR}/anacal/core")
add_custom_target(anacal_build_info
  COMMAND ${CMAKE_COMMAND}
    -DSRC=${PROJECT_SOURCE_DIR}
    -DOUT=${ANACAL_GENERATED_DIR}/anacal/core/build_info.h
    -DVERSION=${PROJECT_VERSION}
    -P ${PROJECT_SOURCE_DIR}/cmake/WriteBuildInfo.cmake
  BYPRODUCTS ${ANACAL_GENERATED_DIR}/anacal/core/build_info.h
  COMMENT "Recording the git revision")
