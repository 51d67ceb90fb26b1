include(GoogleTest)
anacal_gtest(test_core core/core DEPS anacal::core)
anacal_gtest(test_io core/io DEPS anacal::io nlohmann_json::nlohmann_json)
anacal_gtest(test_config core/config DEPS anacal::config nlohmann_json::nlohmann_json)
anacal_gtest(test_psf core/psf DEPS anacal::psf anacal::io anacal::cosmology nlohmann_json::nlohmann_json)
anacal_gtest(test_render core/render DEPS anacal::render anacal::psf anacal::io nlohmann_json::nlohmann_json)
anacal_gtest(test_fpfs core/fpfs DEPS anacal::fpfs anacal::io anacal::psf nlohmann_json::nlohmann_json)
anacal_gtest(test_mask core/mask DEPS anacal::mask anacal::io nlohmann_json::nlohmann_json)
anacal_gtest(test_cosmology core/cosmology DEPS anacal::cosmology nlohmann_json::nlohmann_json)
anacal_gtest(test_lensing core/lensing DEPS anacal::lensing quadmath)
anacal_gtest(test_halo core/halo DEPS anacal::halo nlohmann_json::nlohmann_json)
anacal_gtest(test_cov core/cov DEPS anacal::cov anacal::analysis nlohmann_json::nlohmann_json)
anacal_gtest(test_pipeline core/pipeline DEPS anacal::pipeline)
anacal_gtest(test_analysis core/analysis DEPS anacal::analysis anacal::io anacal::lensing anacal::cosmology
             anacal::sim anacal::render anacal::psf)
anacal_gtest(test_sim core/sim DEPS anacal::sim anacal::lensing anacal::render anacal::psf)
anacal_gtest(test_fit core/fit DEPS anacal::fit anacal::analysis anacal::halo anacal::lensing anacal::cosmology)
anacal_gtest(test_validation core/validation DEPS anacal::validation anacal::analysis anacal::lensing)
anacal_gtest(test_server_status server DEPS anacal_server_status)

# Test tools: small programs the script tests drive.
add_executable(write_sample_catalogue tools/write_sample_catalogue.cpp)
target_link_libraries(write_sample_catalogue PRIVATE anacal::io)

# Python tests run with Debian's interpreter (numpy, astropy); the pyenv python3 lacks them.
set(ANACAL_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with numpy and astropy for the Python tests")
find_program(FITSVERIFY fitsverify)
file(GLOB python_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py")
foreach(test ${python_tests})
  get_filename_component(stem "${test}" NAME_WE)
  add_test(NAME python.${stem} COMMAND ${ANACAL_PYTHON} "${test}")
  set_tests_properties(python.${stem} PROPERTIES LABELS python ENVIRONMENT
    "ANACAL_CLI=$<TARGET_FILE:anacal-cli>;ANACAL_REFERENCE_DIR=${ANACAL_REFERENCE_DIR};FITSVERIFY=${FITSVERIFY};ANACAL_SAMPLE_CATALOGUE_TOOL=$<TARGET_FILE:write_sample_catalogue>")
endforeach()

# Python client tests: the staged anacal_client package (target python_stubs) and, once the
# target exists, the daemon. Exit code 77 = skipped (reported as such by CTest).
set(anacal_client_env "PYTHONPATH=${ANACAL_PYTHON_DIR}")
if(TARGET anacald)
  list(APPEND anacal_client_env "ANACALD=$<TARGET_FILE:anacald>")
endif()
foreach(test ${python_tests})
  get_filename_component(stem "${test}" NAME_WE)
  set_property(TEST python.${stem} APPEND PROPERTY ENVIRONMENT ${anacal_client_env})
  set_property(TEST python.${stem} PROPERTY SKIP_RETURN_CODE 77)
endforeach()

# CLI tests: shell scripts driving the real binary.
file(GLOB cli_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.sh")
foreach(test ${cli_tests})
  get_filename_component(stem "${test}" NAME_WE)
  add_test(NAME cli.${stem} COMMAND bash "${test}")
  set_tests_properties(cli.${stem} PROPERTIES LABELS cli ENVIRONMENT
    "ANACAL_CLI=$<TARGET_FILE:anacal-cli>;ANACAL_REFERENCE_DIR=${ANACAL_REFERENCE_DIR};FITSVERIFY=${FITSVERIFY}")
endforeach()
anacal_gtest(test_server_runtime server/runtime DEPS anacal_server_runtime)
anacal_gtest(test_server_sim_fit_jobs server/services/sim_fit_jobs DEPS anacal_service_sim_fit_jobs)
anacal_gtest(test_server_daemon server/daemon DEPS anacal_daemon anacal_health_proto nlohmann_json::nlohmann_json)
if(TARGET test_server_daemon)
  # The subprocess tests start the real binary.
  add_dependencies(test_server_daemon anacald)
  target_compile_definitions(test_server_daemon PRIVATE ANACALD_BINARY="$<TARGET_FILE:anacald>")
endif()
anacal_gtest(test_server_measure server/services/measure DEPS anacal_server_measure)
anacal_gtest(test_cli_remote client/cli/remote DEPS anacal_cli_remote)
anacal_gtest(test_proto_convert proto/convert DEPS anacal::proto_convert)
anacal_gtest(test_server_validation server/services/validation DEPS anacal_service_validation anacal_cli_validate_remote)
if(TARGET test_server_validation)
  add_dependencies(test_server_validation anacald)
  target_compile_definitions(test_server_validation PRIVATE ANACALD_BINARY="$<TARGET_FILE:anacald>")
endif()

# A bounded load run against the real daemon (tests/tools/anacald_load.cpp): a few clients in
# CTest; 40 and 100 by hand (docs/anacald.md, "Load").
if(TARGET anacald)
  add_executable(anacald_load tools/anacald_load.cpp)
  target_link_libraries(anacald_load PRIVATE anacal_proto anacal_health_proto anacal::io gRPC::grpc++)
  target_include_directories(anacald_load PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/support")
  add_test(NAME server_load.small COMMAND anacald_load $<TARGET_FILE:anacald> "${ANACAL_REFERENCE_DIR}" 6 2)
  set_tests_properties(server_load.small PROPERTIES LABELS server_load)
endif()
