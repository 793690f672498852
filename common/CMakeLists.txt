# fovea::common — volumes, the wavelet transform, the foveal order, map data and tiles (no
# networking here; GDCM only in volume/dicom_series.cpp; GeographicLib only in
# geo/azimuthal.cpp; OpenImageIO only in the image module, image/image_module_oiio.cpp).
add_library(fovea_common
  util/errors.cpp
  util/parallel.cpp
  util/large_buffer.cpp
  util/reserved_array.cpp
  util/process_memory.cpp
  image/image_codec.cpp
  util/bandwidth.cpp
  util/log_text.cpp
  util/token_file.cpp
  volume/volume.cpp
  volume/percentiles.cpp
  volume/phantom.cpp
  volume/volume_io.cpp
  volume/nifti_io.cpp
  volume/nrrd_io.cpp
  volume/den_reader.cpp
  volume/raw_reader.cpp
  volume/image_stack.cpp
  volume/dicom_series.cpp
  volume/metaimage_io.cpp
  wavelet/wavelet_layout.cpp
  wavelet/s_transform.cpp
  wavelet/wavelet_volume.cpp
  wavelet/node_set.cpp
  wavelet/super_voxel_leaves.cpp
  foveal/fovea.cpp
  foveal/foveal_scheduler.cpp
  geo/map_data.cpp
  geo/azimuthal.cpp
  geo/tile_pyramid.cpp
  geo/segment_predicates.cpp
)
add_library(fovea::common ALIAS fovea_common)
target_include_directories(fovea_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fovea_common
  PUBLIC Threads::Threads
  PRIVATE fovea::nifti fovea::teem fovea::gdcm nlohmann_json::nlohmann_json ZLIB::ZLIB
          ${GEOGRAPHICLIB_LIBRARY} ${CMAKE_DL_LIBS})

# The image module (common/image/image_codec.hpp): OpenImageIO's ~245 libraries load only
# when a program first reads or writes an image file. It links nothing of fovea's.
add_library(fovea_image_oiio MODULE image/image_module_oiio.cpp)
target_include_directories(fovea_image_oiio PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fovea_image_oiio PRIVATE OpenImageIO::OpenImageIO)
target_compile_definitions(fovea_common PRIVATE
  FOVEA_IMAGE_MODULE_PATH="$<TARGET_FILE:fovea_image_oiio>")
add_dependencies(fovea_common fovea_image_oiio)

add_subdirectory(tool)
