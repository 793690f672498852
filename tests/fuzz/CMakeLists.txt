# libFuzzer targets (FOVEA_FUZZ=ON, clang): one per decoder a peer or a file reaches, plus the
# client's stores fed a hostile stream. scripts/fuzz.sh builds and runs them; the seed corpora
# live in corpus/<target>/.
set(FOVEA_FUZZ_TARGETS fuzz_frame fuzz_message fuzz_node_batch fuzz_tile_batch fuzz_recording
    fuzz_client_stream fuzz_volume fuzz_map_file)
foreach(target ${FOVEA_FUZZ_TARGETS})
  add_executable(${target} ${target}.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE fovea::proto fovea::common)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_client_stream PRIVATE fovea::client)
target_link_libraries(fuzz_volume PRIVATE fovea::nifti)
add_custom_target(fuzz_all DEPENDS ${FOVEA_FUZZ_TARGETS})
# make_seeds is built with the test suite (tests/CMakeLists.txt): it needs the server's map
# pyramid, whose coroutines clang 14 cannot compile against this libstdc++.
