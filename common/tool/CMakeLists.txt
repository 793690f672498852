# fovea-tool: info, transform and foveate on one volume file (issue 2).
add_library(fovea_tool_commands tool_commands.cpp)
add_library(fovea::tool_commands ALIAS fovea_tool_commands)
target_link_libraries(fovea_tool_commands PUBLIC fovea::common PRIVATE CLI11::CLI11)

add_executable(fovea-tool main.cpp)
target_link_libraries(fovea-tool PRIVATE fovea::tool_commands)
