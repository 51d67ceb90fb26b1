# libFuzzer targets (ANACAL_FUZZ=ON, clang++ only; see scripts/fuzz.sh and fuzz/RESULTS.md).
# Every library of the build is instrumented (-fsanitize=fuzzer-no-link,address,undefined, set in
# the top-level CMakeLists.txt); the targets here add the libFuzzer main.
function(anacal_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

anacal_fuzz_target(fuzz_fits_image DEPS anacal::io)
anacal_fuzz_target(fuzz_fits_header DEPS anacal::io)
anacal_fuzz_target(fuzz_settings DEPS anacal::config)
anacal_fuzz_target(fuzz_estimator_config DEPS anacal_server_measure)
