# fovea::proto — frames, messages, coefficient codec, recordings. No I/O (no sockets, no files).
add_library(fovea_proto
  frame.cpp
  payload_reader.cpp
  wire.cpp
  node_codec.cpp
  node_stream_codec.cpp
  recording.cpp
  map_codec.cpp
)
add_library(fovea::proto ALIAS fovea_proto)
target_link_libraries(fovea_proto PUBLIC fovea::common PRIVATE zstd::libzstd_shared ZLIB::ZLIB)
