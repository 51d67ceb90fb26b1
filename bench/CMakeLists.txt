# Google Benchmark programs; results are recorded in docs/benchmarks.md with the command used.
add_executable(bench_fits bench_fits.cpp)
target_link_libraries(bench_fits PRIVATE anacal::io benchmark::benchmark)

add_executable(bench_fpfs bench_fpfs.cpp)
target_link_libraries(bench_fpfs PRIVATE anacal::fpfs anacal::psf anacal::io anacal::sim anacal::render benchmark::benchmark)
target_compile_definitions(bench_fpfs PRIVATE ANACAL_REFERENCE_DIR="${ANACAL_REFERENCE_DIR}")

add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE anacal::render benchmark::benchmark)

add_executable(bench_fit bench_fit.cpp)
target_link_libraries(bench_fit PRIVATE anacal::fit benchmark::benchmark)

add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE anacal::sim anacal::render anacal::lensing anacal::psf benchmark::benchmark)

add_executable(bench_measure_stream bench_measure_stream.cpp)
target_link_libraries(bench_measure_stream PRIVATE anacal_server_measure benchmark::benchmark)
