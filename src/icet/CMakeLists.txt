# sortlast as IceT (docs/icet.md): two shared libraries that answer IceT 2.2's API with sortlast's
# public compositing library, named by Debian's sonames so that an IceT client (ParaView, VisIt)
# loads them in place of IceT's Core and MPI libraries when their folder comes first on
# LD_LIBRARY_PATH (sortlast-icet-run). Built against Debian's IceT headers (paraview-dev); nothing
# of IceT's code is used.
#
#   build/icet/libvtkIceTCore-pv5.11.so.1   IceT.h: contexts, state, tiles, images, the frame
#   build/icet/libvtkIceTMPI-pv5.11.so.1    IceTMPI.h: IceT communicators over MPI
#   build/bin/sortlast-icet-run             runs a command with build/icet first on the path
#
# cmake --install puts the libraries in <prefix>/<libdir>/sortlast/icet and the script in
# <prefix>/<bindir>.

set(SORTLAST_ICET_SONAME_STEM "-pv5.11")
set(SORTLAST_ICET_DIR "${CMAKE_BINARY_DIR}/icet")

# Only IceT's functions leave the libraries (the version script makes every other symbol local,
# sortlast's static library included), so that sortlast's code inside them can never meet another
# copy of sortlast in the same process.
set(_exports "${CMAKE_CURRENT_SOURCE_DIR}/exports.map")

add_library(sortlast_icet_core SHARED
  context.cpp
  diagnostics.cpp
  state.cpp
  timing.cpp
  tiles.cpp
  image.cpp
  frame.cpp
  compositing.cpp
  developer_stubs.cpp
)
add_library(sortlast_icet_mpi SHARED mpi_communicator.cpp)

foreach(lib IN ITEMS sortlast_icet_core sortlast_icet_mpi)
  target_include_directories(${lib} SYSTEM PRIVATE ${SORTLAST_ICET_INCLUDE_DIR})
  target_include_directories(${lib} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${lib} PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  set_target_properties(${lib} PROPERTIES
    VERSION 5.11 SOVERSION 1
    LIBRARY_OUTPUT_DIRECTORY "${SORTLAST_ICET_DIR}"
    LINK_DEPENDS "${_exports}")
  target_link_options(${lib} PRIVATE "LINKER:--version-script=${_exports}" "LINKER:--exclude-libs,ALL"
                      "LINKER:--no-undefined")
  target_link_libraries(${lib} PRIVATE MPI::MPI_C sortlast_warnings)
endforeach()
set_target_properties(sortlast_icet_core PROPERTIES OUTPUT_NAME "vtkIceTCore${SORTLAST_ICET_SONAME_STEM}")
set_target_properties(sortlast_icet_mpi PROPERTIES OUTPUT_NAME "vtkIceTMPI${SORTLAST_ICET_SONAME_STEM}")
# The compositing library is the only part of sortlast the Core library uses (its public header).
target_link_libraries(sortlast_icet_core PRIVATE sortlast::sortlast)
target_link_libraries(sortlast_icet_mpi PRIVATE sortlast_icet_core)
# The installed libraries find each other in their own folder.
set_target_properties(sortlast_icet_core sortlast_icet_mpi PROPERTIES INSTALL_RPATH "$ORIGIN")

# sortlast-icet-run, for the build tree (next to build/bin/sortlast) and for the installed tree,
# each naming the libraries' folder relative to where the script lies.
include(GNUInstallDirs)
set(SORTLAST_ICET_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/sortlast/icet")
file(RELATIVE_PATH SORTLAST_ICET_RELATIVE_DIR "${CMAKE_BINARY_DIR}/bin" "${SORTLAST_ICET_DIR}")
configure_file(sortlast-icet-run.in "${CMAKE_BINARY_DIR}/bin/sortlast-icet-run" @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
file(RELATIVE_PATH SORTLAST_ICET_RELATIVE_DIR "/${CMAKE_INSTALL_BINDIR}" "/${SORTLAST_ICET_INSTALL_DIR}")
configure_file(sortlast-icet-run.in "${CMAKE_CURRENT_BINARY_DIR}/install/sortlast-icet-run" @ONLY)

if(SORTLAST_INSTALL)
  install(TARGETS sortlast_icet_core sortlast_icet_mpi
    LIBRARY DESTINATION "${SORTLAST_ICET_INSTALL_DIR}" NAMELINK_SKIP)
  install(PROGRAMS "${CMAKE_CURRENT_BINARY_DIR}/install/sortlast-icet-run" DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
