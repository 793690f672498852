# fovea::client — the coefficient store (store/) and the connection to the server (net/,
# the only place besides server/ that sees Asio).
add_library(fovea_client
  store/coefficient_store.cpp
  net/connection.cpp
)
add_library(fovea::client ALIAS fovea_client)
target_link_libraries(fovea_client PUBLIC fovea::proto PRIVATE Boost::headers Threads::Threads)
