# Google Benchmark programs; results are recorded in docs/benchmarks.md with the command used.
add_executable(bench_fits bench_fits.cpp)
target_link_libraries(bench_fits PRIVATE anacal::io benchmark::benchmark)
