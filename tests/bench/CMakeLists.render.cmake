# The render benchmark of issue 4 (thesis Fig. 2.10 a and c, and its VolPack table): thick rays,
# the straightforward method and VolPack (Debian's libvolpack1-dev, a static C library).
# Included from tests/bench/CMakeLists.txt; skipped with a message when VolPack is missing, so
# the rest of the project still builds on machines without it.
find_library(VOLPACK_LIBRARY NAMES libvolpack.a volpack)
find_path(VOLPACK_INCLUDE_DIR NAMES volpack.h)
if(NOT VOLPACK_LIBRARY OR NOT VOLPACK_INCLUDE_DIR)
    message(STATUS "VolPack not found (libvolpack1-dev): bench_render is not built")
    return()
endif()

add_executable(bench_render bench_render.cpp volpack_renderer.cpp)
target_include_directories(bench_render SYSTEM PRIVATE ${VOLPACK_INCLUDE_DIR})
target_link_libraries(bench_render PRIVATE fovea::client ${VOLPACK_LIBRARY} m)
target_compile_definitions(bench_render PRIVATE FOVEA_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")

# The oblique figures of issue 9 (thesis Fig. 2.10 b): time against the viewing angle.
add_executable(bench_oblique bench_oblique.cpp volpack_renderer.cpp)
target_include_directories(bench_oblique SYSTEM PRIVATE ${VOLPACK_INCLUDE_DIR})
target_link_libraries(bench_oblique PRIVATE fovea::client ${VOLPACK_LIBRARY} m)

# Issue 11: the user's number end to end — real fovea-server and fovea-client processes,
# connect to picture on disk — beside downloading the volume and drawing it with VolPack.
add_executable(bench_e2e bench_e2e.cpp volpack_renderer.cpp)
target_include_directories(bench_e2e SYSTEM PRIVATE ${VOLPACK_INCLUDE_DIR})
target_link_libraries(bench_e2e PRIVATE fovea::client ${VOLPACK_LIBRARY} m zstd::libzstd_shared
                      nlohmann_json::nlohmann_json)
target_compile_definitions(bench_e2e PRIVATE
  FOVEA_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets"
  FOVEA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>"
  FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>"
  FOVEA_TOOL_PATH="$<TARGET_FILE:fovea-tool>")
add_dependencies(bench_e2e fovea-server fovea-client fovea-tool)
