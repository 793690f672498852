# fovea::server — catalog, preprocessing cache, Asio sessions; fovea-server.
add_library(fovea_server
  catalog.cpp
  served_volume.cpp
  served_map.cpp
  session.cpp
  session_stream.cpp
  session_policy.cpp
  stream_builder.cpp
  server.cpp
  server_options.cpp
  load_datasets.cpp
)
add_library(fovea::server ALIAS fovea_server)
target_include_directories(fovea_server PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(fovea_server PUBLIC fovea::proto Boost::headers Threads::Threads CLI11::CLI11
                      PRIVATE ${XXHASH_LIBRARY} OpenSSL::SSL)

add_executable(fovea-server main.cpp)
target_link_libraries(fovea-server PRIVATE fovea::server CLI11::CLI11)
