# One test binary per unit, mirroring the modules (STYLE.md "Tests").
# Labels: `unit` (fast, no real data), `integration` (real data sets, processes).
# `ctest -L unit` runs the fast set.
include(GoogleTest)

set(FOVEA_DATASETS_DIR "${PROJECT_SOURCE_DIR}/datasets" CACHE PATH "Fetched real data sets")

add_library(fovea_test_support STATIC support/test_support.cpp support/server_process.cpp
            support/geos_judge.cpp)
target_link_libraries(fovea_test_support PUBLIC fovea::common GTest::gtest PRIVATE GEOS::geos_c)
target_compile_definitions(fovea_test_support PUBLIC
  FOVEA_DATASETS_DIR="${FOVEA_DATASETS_DIR}"
  FOVEA_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# fovea_add_test(NAME SOURCE LABELS... [LIBS ...])
function(fovea_add_test name source)
  cmake_parse_arguments(ARG "" "" "LABELS;LIBS" ${ARGN})
  # `unit` must pass on a fresh clone: a test that reads the fetched data is integration.
  file(READ ${source} text)
  if("unit" IN_LIST ARG_LABELS AND text MATCHES "require_dataset|datasets_dir")
    message(FATAL_ERROR "${name} reads the fetched data sets, so it is labelled integration, not unit")
  endif()
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE fovea_test_support GTest::gtest_main ${ARG_LIBS})
  # One label a binary: gtest_discover_tests flattens a list given in PROPERTIES.
  gtest_discover_tests(${name} PROPERTIES LABELS ${ARG_LABELS} DISCOVERY_TIMEOUT 60)
endfunction()

fovea_add_test(test_volume        common/test_volume.cpp        LABELS unit)
fovea_add_test(test_percentiles   common/test_percentiles.cpp   LABELS unit)
fovea_add_test(test_percentiles_real common/test_percentiles_real.cpp LABELS integration)
fovea_add_test(test_phantom       common/test_phantom.cpp       LABELS unit)
fovea_add_test(test_volume_io     common/test_volume_io.cpp     LABELS unit
               LIBS OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json ZLIB::ZLIB)
fovea_add_test(test_real_datasets common/test_real_datasets.cpp LABELS integration)
# DICOM and MetaImage written from ch2 by Debian's tools (plastimatch, DCMTK, GDCM), run in
# the tests.
fovea_add_test(test_dicom         common/test_dicom.cpp         LABELS integration)
fovea_add_test(test_metaimage     common/test_metaimage.cpp     LABELS integration
               LIBS ZLIB::ZLIB)
fovea_add_test(test_s_transform   common/test_s_transform.cpp   LABELS unit
               LIBS nlohmann_json::nlohmann_json)
fovea_add_test(test_super_voxel_leaves common/test_super_voxel_leaves.cpp LABELS unit)
fovea_add_test(test_foveal_scheduler common/test_foveal_scheduler.cpp LABELS unit)
fovea_add_test(test_fovea         common/test_fovea.cpp         LABELS unit)
fovea_add_test(test_reserved_array common/test_reserved_array.cpp LABELS unit)

# CLI runs: fovea-tool is run as a process and its output matched.
fovea_add_test(test_fovea_tool    common/test_fovea_tool.cpp    LABELS integration
               LIBS OpenImageIO::OpenImageIO)
target_compile_definitions(test_fovea_tool PRIVATE FOVEA_TOOL_PATH="$<TARGET_FILE:fovea-tool>")
add_dependencies(test_fovea_tool fovea-tool)

fovea_add_test(test_wire          proto/test_wire.cpp           LABELS unit LIBS fovea::proto)
fovea_add_test(test_node_codec    proto/test_node_codec.cpp     LABELS unit LIBS fovea::proto)
fovea_add_test(test_node_stream_codec proto/test_node_stream_codec.cpp LABELS unit LIBS fovea::proto)
fovea_add_test(test_recording     proto/test_recording.cpp      LABELS unit LIBS fovea::proto)

fovea_add_test(test_catalog       server/test_catalog.cpp       LABELS integration LIBS fovea::server)
fovea_add_test(test_served_volume server/test_served_volume.cpp LABELS unit LIBS fovea::server)
fovea_add_test(test_served_map    server/test_served_map.cpp    LABELS integration LIBS fovea::server)
fovea_add_test(test_session_policy server/test_session_policy.cpp LABELS unit LIBS fovea::server)
fovea_add_test(test_stream_builder server/test_stream_builder.cpp LABELS unit LIBS fovea::server)
fovea_add_test(test_server_options server/test_server_options.cpp LABELS unit LIBS fovea::server)
fovea_add_test(test_bandwidth     common/test_bandwidth.cpp     LABELS unit)
fovea_add_test(test_log_text      common/test_log_text.cpp      LABELS unit)
fovea_add_test(test_command_line  common/test_command_line.cpp  LABELS integration)
target_compile_definitions(test_command_line PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>"
  FOVEA_TOOL_PATH="$<TARGET_FILE:fovea-tool>")
add_dependencies(test_command_line fovea-server fovea-client fovea-tool)
if(TARGET fovea-view)
  target_compile_definitions(test_command_line PRIVATE FOVEA_VIEW_PATH="$<TARGET_FILE:fovea-view>")
  add_dependencies(test_command_line fovea-view)
endif()


fovea_add_test(test_thick_rays    client/test_thick_rays.cpp    LABELS unit LIBS fovea::client)
fovea_add_test(test_view          client/test_view.cpp          LABELS unit LIBS fovea::client)
fovea_add_test(test_world_view    client/test_world_view.cpp    LABELS unit
               LIBS fovea::client nlohmann_json::nlohmann_json)
fovea_add_test(test_oblique       client/test_oblique.cpp       LABELS unit LIBS fovea::client)
fovea_add_test(test_coefficient_store client/test_coefficient_store.cpp LABELS unit
               LIBS fovea::client)
fovea_add_test(test_oblique_real  client/test_oblique_real.cpp  LABELS integration
               LIBS fovea::client)
fovea_add_test(test_super_voxel_octree client/test_super_voxel_octree.cpp LABELS unit
               LIBS fovea::client)
fovea_add_test(test_slices        client/test_slices.cpp        LABELS unit LIBS fovea::client)
fovea_add_test(test_annotations   client/test_annotations.cpp   LABELS unit LIBS fovea::client)
fovea_add_test(test_transfer_function client/test_transfer_function.cpp LABELS unit
               LIBS fovea::client nlohmann_json::nlohmann_json)
fovea_add_test(test_tf_colorspace client/test_tf_colorspace.cpp LABELS unit
               LIBS fovea::client nlohmann_json::nlohmann_json)
fovea_add_test(test_labels        client/test_labels.cpp        LABELS unit LIBS fovea::client)
fovea_add_test(test_label_render  client/test_label_render.cpp  LABELS unit LIBS fovea::client)
fovea_add_test(test_labels_real   client/test_labels_real.cpp   LABELS integration
               LIBS fovea::client)
fovea_add_test(test_tf_options    client/test_tf_options.cpp    LABELS unit
               LIBS fovea::client CLI11::CLI11)
fovea_add_test(test_image_io      client/test_image_io.cpp      LABELS unit
               LIBS fovea::client OpenImageIO::OpenImageIO)

fovea_add_test(test_map_data      common/test_map_data.cpp      LABELS integration)
fovea_add_test(test_azimuthal     common/test_azimuthal.cpp     LABELS unit LIBS ${GEOGRAPHICLIB_LIBRARY})
fovea_add_test(test_tile_pyramid  common/test_tile_pyramid.cpp  LABELS integration)
fovea_add_test(test_segment_predicates common/test_segment_predicates.cpp LABELS unit
               LIBS Boost::headers)
fovea_add_test(test_map_codec     proto/test_map_codec.cpp      LABELS unit LIBS fovea::proto)
fovea_add_test(test_map_store     client/test_map_store.cpp     LABELS unit LIBS fovea::client)
fovea_add_test(test_fisheye       client/test_fisheye.cpp       LABELS unit LIBS fovea::client)
fovea_add_test(test_line_smoothing client/test_line_smoothing.cpp LABELS unit
               LIBS fovea::client GEOS::geos_c)
# The smoothing's internal pieces (client/map/smoothing/), each alone.
fovea_add_test(test_bezier_fit    client/test_bezier_fit.cpp    LABELS unit LIBS fovea::client)
fovea_add_test(test_disc_problem  client/test_disc_problem.cpp  LABELS unit LIBS fovea::client)
fovea_add_test(test_segment_grid  client/test_segment_grid.cpp  LABELS unit LIBS fovea::client)
fovea_add_test(test_segment_grid_real client/test_segment_grid_real.cpp LABELS integration
               LIBS fovea::client)
fovea_add_test(test_map_drawing   client/test_map_drawing.cpp   LABELS unit
               LIBS fovea::client PkgConfig::CAIRO nlohmann_json::nlohmann_json)

# A real fovea-server child process on loopback.
fovea_add_test(test_streaming     integration/test_streaming.cpp LABELS integration
               LIBS fovea::client)
target_compile_definitions(test_streaming PRIVATE FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>")
add_dependencies(test_streaming fovea-server)

# Hand-written peers against a real fovea-server (issue 10).
fovea_add_test(test_server_hardening integration/test_server_hardening.cpp LABELS integration)
target_compile_definitions(test_server_hardening PRIVATE FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>")
add_dependencies(test_server_hardening fovea-server)

fovea_add_test(test_map_streaming integration/test_map_streaming.cpp LABELS integration
               LIBS fovea::client)
target_compile_definitions(test_map_streaming PRIVATE FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>")
add_dependencies(test_map_streaming fovea-server)

fovea_add_test(test_map_pipeline  integration/test_map_pipeline.cpp LABELS integration
               LIBS fovea::client nlohmann_json::nlohmann_json)
target_compile_definitions(test_map_pipeline PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
add_dependencies(test_map_pipeline fovea-server fovea-client)
fovea_add_test(test_map_labels    integration/test_map_labels.cpp LABELS integration
               LIBS fovea::client nlohmann_json::nlohmann_json ${GEOGRAPHICLIB_LIBRARY})
target_compile_definitions(test_map_labels PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
add_dependencies(test_map_labels fovea-server fovea-client)

# A fake server written from PROTOCOL.md against the real fovea-client; whole-world and
# antimeridian maps from the real fovea-server.
fovea_add_test(test_hostile_server integration/test_hostile_server.cpp LABELS integration
               LIBS fovea::proto)
target_compile_definitions(test_hostile_server PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
add_dependencies(test_hostile_server fovea-server fovea-client)

# TLS, tokens and the plain-text refusals against real processes, with certificates the test
# makes itself (issue 10).
fovea_add_test(test_tls           integration/test_tls.cpp      LABELS integration
               LIBS fovea::client)
target_compile_definitions(test_tls PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
add_dependencies(test_tls fovea-server fovea-client)

fovea_add_test(test_headless_client integration/test_headless_client.cpp LABELS integration
               LIBS fovea::client nlohmann_json::nlohmann_json)
target_compile_definitions(test_headless_client PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
add_dependencies(test_headless_client fovea-server fovea-client)

# The display range (the data's percentiles) from the server's cache to the picture, and
# version-1/2 peers on either side.
fovea_add_test(test_display_range integration/test_display_range.cpp LABELS integration
               LIBS fovea::client)
target_compile_definitions(test_display_range PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
add_dependencies(test_display_range fovea-server fovea-client)

fovea_add_test(test_annotated_client integration/test_annotated_client.cpp LABELS integration
               LIBS fovea::client)
target_compile_definitions(test_annotated_client PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
add_dependencies(test_annotated_client fovea-server fovea-client)
fovea_add_test(test_labels_client integration/test_labels_client.cpp LABELS integration
               LIBS fovea::client)
target_compile_definitions(test_labels_client PRIVATE
  FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
add_dependencies(test_labels_client fovea-server fovea-client)
if(TARGET fovea-view)
  target_compile_definitions(test_labels_client PRIVATE FOVEA_VIEW_PATH="$<TARGET_FILE:fovea-view>")
  add_dependencies(test_labels_client fovea-view)
endif()

# fovea-view under an Xvfb the test starts itself (only when fovea-view is built).
if(TARGET fovea-view)
  fovea_add_test(test_fovea_view integration/test_fovea_view.cpp LABELS integration
                 LIBS fovea::client)
  target_compile_definitions(test_fovea_view PRIVATE
    FOVEA_SERVER_PATH="$<TARGET_FILE:fovea-server>" FOVEA_VIEW_PATH="$<TARGET_FILE:fovea-view>"
    FOVEA_CLIENT_PATH="$<TARGET_FILE:fovea-client>")
  add_dependencies(test_fovea_view fovea-server fovea-view fovea-client)
  fovea_add_test(test_view_layout client/test_view_layout.cpp LABELS unit LIBS fovea::view_app)
  fovea_add_test(test_view_picking client/test_view_picking.cpp LABELS unit
                 LIBS fovea::view_app fovea::client_app fovea::client fovea::proto)
  fovea_add_test(test_view_gesture client/test_view_gesture.cpp LABELS unit LIBS fovea::view_app
                 fovea::client)
  fovea_add_test(test_view_screenshot_wait client/test_view_screenshot_wait.cpp LABELS unit
                 LIBS fovea::view_app)
endif()

# The multiscale pyramid bench_e2e compares against (issue 11): a header in tests/bench,
# tested whether or not the benchmarks are built.
fovea_add_test(test_multiscale_pyramid bench/test_multiscale_pyramid.cpp LABELS unit)

if(FOVEA_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The fuzz targets' seed corpora generator (scripts/fuzz.sh --seeds); the targets themselves
# build with clang in build-fuzz (tests/fuzz/CMakeLists.txt).
add_executable(make_seeds fuzz/make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE fovea::proto fovea::common fovea::server ZLIB::ZLIB)
