# Google Benchmark programs (built in Release; run them by hand, see docs/benchmarks/).
find_package(benchmark REQUIRED)

add_executable(mpcmpnet_bench_steer bench_steer.cpp)
target_link_libraries(mpcmpnet_bench_steer PRIVATE mpcmpnet benchmark::benchmark)
