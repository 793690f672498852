# fovea-view, the GLFW front end (issue 6). Optional: a machine without GLFW, OpenGL or
# Dear ImGui still builds everything else, headless client included.
find_package(OpenGL)
pkg_check_modules(GLFW3 IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI IMPORTED_TARGET imgui)

if(NOT TARGET OpenGL::GL)
  message(STATUS "fovea-view skipped: OpenGL not found")
  return()
endif()
if(NOT GLFW3_FOUND)
  message(STATUS "fovea-view skipped: GLFW (glfw3) not found")
  return()
endif()
if(NOT IMGUI_FOUND)
  message(STATUS "fovea-view skipped: Dear ImGui (imgui) not found")
  return()
endif()

add_library(fovea_view_app STATIC window.cpp view_app.cpp volume_view.cpp stream_threads.cpp
            volume_app.cpp volume_input.cpp volume_script.cpp volume_screenshot.cpp
            volume_draw.cpp gesture.cpp screenshot_wait.cpp map_view.cpp script.cpp picking.cpp)
add_library(fovea::view_app ALIAS fovea_view_app)
target_link_libraries(fovea_view_app PUBLIC fovea::client_app
                      PRIVATE fovea::client CLI11::CLI11 Threads::Threads PkgConfig::IMGUI
                              PkgConfig::GLFW3 OpenGL::GL)

add_executable(fovea-view main_view.cpp)
target_link_libraries(fovea-view PRIVATE fovea::view_app)
