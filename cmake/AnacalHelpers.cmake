# anacal_core_library(NAME DEPS ...): a core library from core/<name>/src/*.cpp with public headers
# in core/<name>/include. Core libraries never link gRPC or Protobuf.
function(anacal_core_library name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
  if(NOT sources)
    message(FATAL_ERROR "core/${name} has no sources")
  endif()
  add_library(anacal_${name} STATIC ${sources})
  add_library(anacal::${name} ALIAS anacal_${name})
  target_include_directories(anacal_${name} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
  target_link_libraries(anacal_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(anacal_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# anacal_gtest(NAME DIR DEPS ...): one GoogleTest executable from tests/<dir>/*.cpp, registered with
# CTest test by test. Tests get ANACAL_REFERENCE_DIR (tests/data/reference) and ANACAL_SOURCE_DIR as compile definitions.
function(anacal_gtest name dir)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/tests/${dir}/*.cpp")
  if(NOT sources)
    message(WARNING "tests/${dir} has no tests yet")
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests/support")
  target_compile_definitions(${name} PRIVATE
    ANACAL_REFERENCE_DIR="${ANACAL_REFERENCE_DIR}" ANACAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${dir}")
endfunction()
