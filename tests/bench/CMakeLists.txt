# Benchmarks: run on demand (scripts/bench.sh), never as tests. Medians go in docs/performance.md.
add_executable(bench_transform bench_transform.cpp)
target_link_libraries(bench_transform PRIVATE fovea::common benchmark::benchmark)

add_executable(bench_server bench_server.cpp)
target_link_libraries(bench_server PRIVATE fovea::server fovea::client)
target_compile_definitions(bench_server PRIVATE FOVEA_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")
include(CMakeLists.render.cmake OPTIONAL)

add_executable(bench_map bench_map.cpp)
target_link_libraries(bench_map PRIVATE fovea::server fovea::client_app nlohmann_json::nlohmann_json)
target_compile_definitions(bench_map PRIVATE FOVEA_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")

add_executable(bench_bytes bench_bytes.cpp)
target_link_libraries(bench_bytes PRIVATE fovea::proto fovea::common zstd::libzstd_shared ZLIB::ZLIB)
target_compile_definitions(bench_bytes PRIVATE FOVEA_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")

# The smoother's segment queries: our grids against Boost.Geometry's R-tree, our orientation
# against GEOS's (docs/performance.md).
add_executable(bench_segment_index bench_segment_index.cpp)
target_link_libraries(bench_segment_index PRIVATE fovea::client Boost::headers GEOS::geos_c
                      benchmark::benchmark)
target_compile_definitions(bench_segment_index PRIVATE FOVEA_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")

