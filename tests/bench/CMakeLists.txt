# Benchmarks: run on demand (scripts/bench.sh), never as tests. Medians go in the README.
add_executable(bench_transform bench_transform.cpp)
target_link_libraries(bench_transform PRIVATE fovea::common benchmark::benchmark)
