cmake_minimum_required(VERSION 3.25)
project(fovea VERSION 0.1.0 LANGUAGES C CXX)

# Foveated remote visualization: see README.md and ../shared/DESIGN.md.

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FOVEA_BUILD_TESTS "Build the test suite" ON)
option(FOVEA_BUILD_BENCH "Build the benchmarks under tests/bench" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)

# Every third-party dependency is found here, once; modules link what they need.
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(NIFTI REQUIRED CONFIG)
find_package(Teem REQUIRED CONFIG PATHS /usr/lib/Teem-1.12.0 /usr/lib/x86_64-linux-gnu/Teem-1.12.0)
find_package(OpenImageIO REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
if(FOVEA_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(FOVEA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Teem ships no imported target; wrap it so modules link it like the others.
add_library(fovea_teem INTERFACE)
target_include_directories(fovea_teem INTERFACE ${Teem_INCLUDE_DIRS})
target_link_directories(fovea_teem INTERFACE ${Teem_LIBRARY_DIRS})
target_link_libraries(fovea_teem INTERFACE ${Teem_LIBRARIES})
add_library(fovea::teem ALIAS fovea_teem)

add_subdirectory(common)

if(FOVEA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
