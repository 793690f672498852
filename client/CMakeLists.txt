# fovea::client — what a client does with a stream: store/ (coefficients held and the
# super-voxel octree), render/ (thick rays, references, transfer functions; no sockets, no
# files), net/ (the connection: Asio only here), io/ (image files, through common's image module),
# map/ (fisheye, smoothing, drawing). Cairo draws the maps (map_drawing.cpp) and the text of
# the picture annotations (render/annotations.cpp), nowhere else.
add_library(fovea_client
  store/coefficient_store.cpp
  store/super_voxel_octree.cpp
  render/image.cpp
  render/slices.cpp
  render/transfer_function.cpp
  render/view.cpp
  render/thick_ray_renderer.cpp
  render/reference_renderers.cpp
  render/world_view.cpp
  render/oblique_renderer.cpp
  render/render_view.cpp
  render/picking.cpp
  render/orientation.cpp
  render/annotations.cpp
  net/connection.cpp
  io/image_io.cpp
  io/png_file.cpp
  io/recording_file.cpp
  map/planar_map.cpp
  map/geometry.cpp
  map/line_smoothing.cpp
  map/smoothing/segment_grid.cpp
  map/smoothing/original_index.cpp
  map/smoothing/line_network.cpp
  map/smoothing/bezier_fit.cpp
  map/smoothing/disc_problem.cpp
  map/fisheye.cpp
  map/map_view.cpp
  map/map_store.cpp
  map/map_drawing.cpp
  map/map_labels.cpp
)
add_library(fovea::client ALIAS fovea_client)
target_link_libraries(fovea_client PUBLIC fovea::proto
                      PRIVATE Boost::headers Threads::Threads OpenSSL::SSL PNG::PNG
                              nlohmann_json::nlohmann_json PkgConfig::CAIRO)

# The headless front end: a library the tests link, and a thin main.
add_library(fovea_client_app app/player.cpp app/headless.cpp app/map_command.cpp app/layout.cpp
            app/composition.cpp)
add_library(fovea::client_app ALIAS fovea_client_app)
target_link_libraries(fovea_client_app PUBLIC fovea::client
                      PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(fovea-client app/main_headless.cpp)
target_link_libraries(fovea-client PRIVATE fovea::client_app)

# The GLFW front end, fovea-view (optional: skipped without GLFW, OpenGL or Dear ImGui).
add_subdirectory(app/view)
