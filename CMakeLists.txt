cmake_minimum_required(VERSION 3.25)
project(fovea VERSION 0.1.0 LANGUAGES C CXX)

# Foveated remote visualization: see README.md and docs/design.md.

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

# Sanitizer builds (scripts/test.sh --sanitize address,undefined | thread): every target is
# instrumented, and any report ends the process, so a test cannot pass over one.
set(FOVEA_SANITIZE "" CACHE STRING "Sanitizers for the whole build, e.g. address,undefined or thread")
if(FOVEA_SANITIZE)
  add_compile_options(-fsanitize=${FOVEA_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${FOVEA_SANITIZE})
endif()
# libFuzzer targets under tests/fuzz (scripts/fuzz.sh; clang only): the libraries get
# coverage instrumentation and ASan+UBSan; only the fuzz targets link libFuzzer's main.
option(FOVEA_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(FOVEA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FOVEA_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every third-party dependency is found here, once; modules link what they need.
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(OpenImageIO REQUIRED CONFIG)
# Debian's OpenImageIO target names /usr/include/opencv4, which exists only with OpenCV's
# headers; fovea uses no OpenCV, so the path is dropped rather than pulling OpenCV in.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    list(FILTER dirs EXCLUDE REGEX "opencv")
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${dirs}")
  endif()
endforeach()
find_package(nlohmann_json REQUIRED CONFIG)
find_package(zstd REQUIRED CONFIG)
find_package(Boost 1.74 REQUIRED)
# TLS for the sessions (issue 10): Boost.Asio's ssl::stream over the system's OpenSSL.
find_package(OpenSSL REQUIRED)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_library(GEOGRAPHICLIB_LIBRARY GeographicLib REQUIRED)
find_package(GEOS CONFIG REQUIRED)  # the tests' independent judge of crossings
find_library(XXHASH_LIBRARY xxhash REQUIRED)
find_package(CLI11 REQUIRED CONFIG)
if(FOVEA_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(FOVEA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Debian's NIFTIConfig.cmake points at /usr/lib instead of the multiarch folder, so nifticlib
# is found by hand and wrapped like the others.
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
add_library(fovea_nifti INTERFACE)
target_include_directories(fovea_nifti INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(fovea_nifti INTERFACE ${NIFTI2_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ZLIB::ZLIB m)
add_library(fovea::nifti ALIAS fovea_nifti)

# Teem's TeemConfig.cmake names its build machine's library path; find it by hand too.
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem REQUIRED)
add_library(fovea_teem INTERFACE)
target_include_directories(fovea_teem INTERFACE ${TEEM_INCLUDE_DIR})
target_link_libraries(fovea_teem INTERFACE ${TEEM_LIBRARY})
add_library(fovea::teem ALIAS fovea_teem)

# GDCM (DICOM series): Debian's config (lib/<multiarch>/gdcm-3.0) imports one target per
# library; gdcmMSFF (the image reader and its codecs) brings the rest and the include path.
find_package(GDCM REQUIRED CONFIG)
add_library(fovea_gdcm INTERFACE)
target_link_libraries(fovea_gdcm INTERFACE gdcmMSFF)
add_library(fovea::gdcm ALIAS fovea_gdcm)

add_subdirectory(common)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)

if(FOVEA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FOVEA_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
