cmake_minimum_required(VERSION 3.25)
project(sortlast VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SORTLAST_WERROR "Treat compiler warnings as errors" OFF)
option(SORTLAST_BUILD_TESTS "Build the test suite" ON)
option(SORTLAST_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SORTLAST_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see scripts/fuzz)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(MPI REQUIRED COMPONENTS CXX)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)  # threads inside a rank (render/)

add_library(sortlast_warnings INTERFACE)
target_compile_options(sortlast_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports false -Wrestrict positives inside std::string at -O2 and above (GCC bug 105329).
  target_compile_options(sortlast_warnings INTERFACE -Wno-restrict)
endif()
if(SORTLAST_WERROR)
  target_compile_options(sortlast_warnings INTERFACE -Werror)
endif()

# Where named volumes are found when neither --data-dir nor $SORTLAST_DATA is given.
set(SORTLAST_SOURCE_DATA_DIR "${CMAKE_SOURCE_DIR}/data")

add_subdirectory(src/sortlast)
add_subdirectory(apps)

if(SORTLAST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SORTLAST_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(SORTLAST_FUZZ)
  add_subdirectory(fuzz)
endif()
