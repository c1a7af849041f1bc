# Benchmarks, run by hand (never by the test suite): see docs/performance.md and docs/results.md.
find_package(benchmark REQUIRED)
add_executable(compositing_benchmark compositing_benchmark.cpp)
target_link_libraries(compositing_benchmark PRIVATE sortlast_composite benchmark::benchmark sortlast_warnings)
target_include_directories(compositing_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The machine's memcpy, memory read and MPI bandwidths for the compositing bound
# (bench/compositing_bound.py); bench/paper_sweep.py runs it at its start.
add_executable(limits limits.cpp)
target_link_libraries(limits PRIVATE MPI::MPI_CXX CLI11::CLI11 nlohmann_json::nlohmann_json sortlast_warnings)

# The IceT peer (icet_peer.cpp), built only when IceT 2.2 as Debian's ParaView 5.11 ships it is
# found (cmake/icet.cmake): installed (paraview-dev), or unpacked by scripts/get-peers into a folder
# given as -DSORTLAST_ICET_ROOT=<folder holding usr/>. Where sortlast's IceT libraries are built
# too, the same source is also built against them (icet_peer_sortlast): the two must give the
# same images (tests/icet).
if(SORTLAST_ICET_LIBRARIES_FOUND)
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
  message(STATUS "IceT's libraries not found (libvtkIceTCore-pv5.11, libvtkIceTMPI-pv5.11): bench/icet_peer "
                 "is not built. Run scripts/get-peers, or pass -DSORTLAST_ICET_ROOT=<folder>.")
endif()
if(SORTLAST_HAVE_ICET_SHIM)
  add_executable(icet_peer_sortlast icet_peer.cpp)
  target_include_directories(icet_peer_sortlast SYSTEM PRIVATE ${SORTLAST_ICET_INCLUDE_DIR})
  target_link_libraries(icet_peer_sortlast PRIVATE sortlast_icet_mpi sortlast_icet_core sortlast_io MPI::MPI_CXX
                                                   CLI11::CLI11 nlohmann_json::nlohmann_json sortlast_warnings)
endif()

