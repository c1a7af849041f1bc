cmake_minimum_required(VERSION 3.25)
project(sortlast VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# A default build type only for this project's own build, never for a project that includes it.
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The apps, tests and benchmarks are built by default only when sortlast is the top-level project;
# a parent project that adds it with add_subdirectory gets the libraries alone.
option(SORTLAST_WERROR "Treat compiler warnings as errors" OFF)
option(SORTLAST_BUILD_APPS "Build the sortlast command" ${PROJECT_IS_TOP_LEVEL})
option(SORTLAST_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(SORTLAST_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(SORTLAST_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see scripts/fuzz)" OFF)
# The renderer side (volume, partition, render, io) needs libpng, zlib and nlohmann-json; the
# compositing library needs MPI alone.
if(SORTLAST_BUILD_APPS OR SORTLAST_BUILD_TESTS OR SORTLAST_BUILD_BENCHMARKS OR SORTLAST_FUZZ)
  set(_sortlast_render_default ON)
else()
  set(_sortlast_render_default OFF)
endif()
option(SORTLAST_BUILD_RENDER "Build the renderer libraries (volume, partition, render, io)" ${_sortlast_render_default})
# Rank 0's server of `sortlast view` (src/sortlast/view/) needs Boost.Beast and libjpeg-turbo too.
option(SORTLAST_BUILD_VIEW "Build the viewer's server (src/sortlast/view/)" ${SORTLAST_BUILD_RENDER})
# sortlast as IceT (src/icet/, docs/icet.md): AUTO builds it when Debian's IceT headers
# (paraview-dev) are found; ON requires them; OFF neither looks for them nor builds it.
set(SORTLAST_BUILD_ICET AUTO CACHE STRING "Build the IceT-compatible libraries of src/icet/ (AUTO, ON or OFF)")
set_property(CACHE SORTLAST_BUILD_ICET PROPERTY STRINGS AUTO ON OFF)
option(SORTLAST_BUILD_PYTHON "Build the Python module (python/; pip install . sets it)" OFF)
option(SORTLAST_INSTALL "Install the libraries, public headers and CMake package" ${PROJECT_IS_TOP_LEVEL})
if(NOT SORTLAST_BUILD_RENDER AND (SORTLAST_BUILD_APPS OR SORTLAST_BUILD_TESTS OR SORTLAST_BUILD_BENCHMARKS))
  message(FATAL_ERROR "SORTLAST_BUILD_APPS, _TESTS and _BENCHMARKS need SORTLAST_BUILD_RENDER=ON")
endif()
if(SORTLAST_BUILD_VIEW AND NOT SORTLAST_BUILD_RENDER)
  message(FATAL_ERROR "SORTLAST_BUILD_VIEW needs SORTLAST_BUILD_RENDER=ON")
endif()

if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()

# The libraries' link interfaces name MPI's targets (and the renderer's those of its static
# libraries' dependencies), which a parent project must see too: made global when this directory
# is the one that creates them.
set(_sortlast_interface_targets MPI::MPI_C MPI::MPI_CXX)
if(SORTLAST_BUILD_RENDER)
  list(APPEND _sortlast_interface_targets PNG::PNG ZLIB::ZLIB nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
       hwy::hwy Threads::Threads pugixml::pugixml PkgConfig::LZ4 HDF5::HDF5)
endif()
set(_sortlast_targets_made_here)
foreach(_t IN LISTS _sortlast_interface_targets)
  if(NOT TARGET ${_t})
    list(APPEND _sortlast_targets_made_here ${_t})
  endif()
endforeach()
find_package(MPI REQUIRED COMPONENTS C CXX)
# Everything else is found only where it is needed.
if(SORTLAST_BUILD_RENDER)
  find_package(PNG REQUIRED)
  find_package(ZLIB REQUIRED)
  find_package(nlohmann_json REQUIRED)
  find_package(OpenMP REQUIRED COMPONENTS CXX)  # threads inside a rank (render/)
  # The SIMD ray caster (render/raycast_simd.cpp) is written with Google Highway (libhwy-dev).
  find_package(hwy 1.0 CONFIG REQUIRED)
  find_package(Threads REQUIRED)  # io/'s FrameWriter thread
  # volume/'s .vti reader: its XML through pugixml (libpugixml-dev), LZ4 blocks through liblz4-dev.
  find_package(pugixml CONFIG REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
  # HDF5 volumes (volume/hdf5.cpp), read collectively through MPI-IO by partition/hdf5_read.cpp
  # when HDF5 was built for MPI (Debian's libhdf5-openmpi-dev); a serial HDF5 reads independently.
  set(HDF5_PREFER_PARALLEL TRUE)
  find_package(HDF5 REQUIRED COMPONENTS C)
endif()
foreach(_t IN LISTS _sortlast_targets_made_here)
  if(NOT PROJECT_IS_TOP_LEVEL AND TARGET ${_t})
    set_target_properties(${_t} PROPERTIES IMPORTED_GLOBAL TRUE)
  endif()
endforeach()
if(SORTLAST_BUILD_APPS OR SORTLAST_BUILD_BENCHMARKS)
  find_package(CLI11 REQUIRED)
endif()
if(SORTLAST_BUILD_APPS)
  find_package(fmt REQUIRED)
endif()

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
set(SORTLAST_SOURCE_DATA_DIR "${PROJECT_SOURCE_DIR}/data")

# The Python modules link the static libraries into shared objects.
if(SORTLAST_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
add_subdirectory(src/sortlast)
if(NOT SORTLAST_BUILD_ICET STREQUAL "OFF" OR SORTLAST_BUILD_BENCHMARKS)
  include(cmake/icet.cmake)
endif()
if(SORTLAST_BUILD_ICET STREQUAL "ON" AND NOT SORTLAST_ICET_HEADERS_FOUND)
  message(FATAL_ERROR "SORTLAST_BUILD_ICET=ON needs IceT's headers (IceT.h, IceTMPI.h under "
                      "/usr/include/paraview-5.11/vtkicet/src/include): install Debian's paraview-dev")
endif()
if(NOT SORTLAST_BUILD_ICET STREQUAL "OFF" AND SORTLAST_ICET_HEADERS_FOUND)
  message(STATUS "IceT headers found: building sortlast's IceT-compatible libraries in ${CMAKE_BINARY_DIR}/icet")
  add_subdirectory(src/icet)
  set(SORTLAST_HAVE_ICET_SHIM TRUE)
else()
  set(SORTLAST_HAVE_ICET_SHIM FALSE)
endif()
if(SORTLAST_BUILD_APPS)
  add_subdirectory(apps)
endif()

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
if(SORTLAST_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(SORTLAST_INSTALL)
  include(cmake/install.cmake)
endif()
