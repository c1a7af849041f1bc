# Benchmarks, run by hand (never by the test suite): see docs/performance.md and docs/results.md.
find_package(benchmark REQUIRED)
add_executable(compositing_benchmark compositing_benchmark.cpp)
target_link_libraries(compositing_benchmark PRIVATE sortlast_composite benchmark::benchmark sortlast_warnings)
target_include_directories(compositing_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The IceT peer (icet_peer.cpp), built only when IceT 2.2 as Debian's ParaView 5.11 ships it is
# found: installed (paraview-dev), or unpacked by scripts/get-peers into a folder given as
# -DSORTLAST_ICET_ROOT=<folder holding usr/>.
set(SORTLAST_ICET_ROOT "" CACHE PATH "Folder with usr/include/paraview-5.11 and usr/lib of IceT (scripts/get-peers); empty: the system's")
set(_icet_prefixes)
if(SORTLAST_ICET_ROOT)
  list(APPEND _icet_prefixes "${SORTLAST_ICET_ROOT}/usr")
endif()
list(APPEND _icet_prefixes /usr)
set(_icet_include_hints)
set(_icet_lib_hints)
foreach(prefix IN LISTS _icet_prefixes)
  list(APPEND _icet_include_hints "${prefix}/include/paraview-5.11/vtkicet/src/include")
  list(APPEND _icet_lib_hints "${prefix}/lib/${CMAKE_LIBRARY_ARCHITECTURE}" "${prefix}/lib")
endforeach()
# Searched afresh whenever the root changes.
if(NOT "${SORTLAST_ICET_ROOT}" STREQUAL "${_SORTLAST_ICET_ROOT_SEARCHED}")
  unset(SORTLAST_ICET_INCLUDE_DIR CACHE)
  unset(SORTLAST_ICET_CORE_LIBRARY CACHE)
  unset(SORTLAST_ICET_MPI_LIBRARY CACHE)
  set(_SORTLAST_ICET_ROOT_SEARCHED "${SORTLAST_ICET_ROOT}" CACHE INTERNAL "")
endif()
find_path(SORTLAST_ICET_INCLUDE_DIR IceT.h PATHS ${_icet_include_hints} NO_DEFAULT_PATH)
find_library(SORTLAST_ICET_CORE_LIBRARY vtkIceTCore-pv5.11 PATHS ${_icet_lib_hints} NO_DEFAULT_PATH)
find_library(SORTLAST_ICET_MPI_LIBRARY vtkIceTMPI-pv5.11 PATHS ${_icet_lib_hints} NO_DEFAULT_PATH)

if(SORTLAST_ICET_INCLUDE_DIR AND SORTLAST_ICET_CORE_LIBRARY AND SORTLAST_ICET_MPI_LIBRARY)
  message(STATUS "IceT found: ${SORTLAST_ICET_INCLUDE_DIR}; building bench/icet_peer")
  add_executable(icet_peer icet_peer.cpp)
  # IceT's headers are C; they are system headers here so that our warnings skip them.
  target_include_directories(icet_peer SYSTEM PRIVATE ${SORTLAST_ICET_INCLUDE_DIR})
  target_link_libraries(icet_peer PRIVATE ${SORTLAST_ICET_MPI_LIBRARY} ${SORTLAST_ICET_CORE_LIBRARY} sortlast_io
                                          MPI::MPI_CXX CLI11::CLI11 nlohmann_json::nlohmann_json sortlast_warnings)
  # The libraries from scripts/get-peers are not on the loader's path: record where they are.
  get_filename_component(_icet_libdir "${SORTLAST_ICET_CORE_LIBRARY}" DIRECTORY)
  set_target_properties(icet_peer PROPERTIES BUILD_RPATH "${_icet_libdir}" INSTALL_RPATH "${_icet_libdir}")
else()
  message(STATUS "IceT not found (no IceT.h under paraview-5.11/vtkicet/src/include, or no "
                 "libvtkIceTCore-pv5.11/libvtkIceTMPI-pv5.11): bench/icet_peer is not built. "
                 "Run scripts/get-peers, or pass -DSORTLAST_ICET_ROOT=<folder>.")
endif()
