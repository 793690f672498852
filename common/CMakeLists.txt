# fovea::common — volumes, the wavelet transform, the foveal order, map data and tiles (no
# networking here; GeographicLib only in geo/azimuthal.cpp).
add_library(fovea_common
  util/errors.cpp
  util/parallel.cpp
  util/large_buffer.cpp
  util/reserved_array.cpp
  util/process_memory.cpp
  util/bandwidth.cpp
  util/log_text.cpp
  util/token_file.cpp
  volume/volume.cpp
  volume/phantom.cpp
  volume/volume_io.cpp
  volume/nifti_io.cpp
  volume/nrrd_io.cpp
  volume/den_reader.cpp
  volume/raw_reader.cpp
  volume/image_stack.cpp
  wavelet/wavelet_layout.cpp
  wavelet/s_transform.cpp
  wavelet/wavelet_volume.cpp
  wavelet/node_set.cpp
  wavelet/foveated_octree.cpp
  foveal/fovea.cpp
  foveal/foveal_scheduler.cpp
  geo/map_data.cpp
  geo/azimuthal.cpp
  geo/tile_pyramid.cpp
)
add_library(fovea::common ALIAS fovea_common)
target_include_directories(fovea_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fovea_common
  PUBLIC Threads::Threads
  PRIVATE fovea::nifti fovea::teem OpenImageIO::OpenImageIO
          nlohmann_json::nlohmann_json ZLIB::ZLIB ${GEOGRAPHICLIB_LIBRARY})

add_subdirectory(tool)
