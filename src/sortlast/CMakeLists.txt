# The compositing library (image, encode, schedule, composite, comm, and the public C and C++ APIs
# of include/sortlast/) is one library, `sortlast` (sortlast::sortlast), which knows nothing of
# volumes. The renderer side is one static library per layer; data flows
# volume -> partition -> render -> composite -> io.

add_library(sortlast_compositing)
add_library(sortlast::sortlast ALIAS sortlast_compositing)
set_target_properties(sortlast_compositing PROPERTIES
  OUTPUT_NAME sortlast EXPORT_NAME sortlast POSITION_INDEPENDENT_CODE ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(sortlast_compositing PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(sortlast_compositing PUBLIC cxx_std_20)
# The public headers name MPI_Comm, so MPI is part of the interface: MPI's C++ target where the
# consumer enables C++ (whose <mpi.h> may bring in Open MPI's C++ bindings), else the C one. The
# library itself uses the C API only and is built without those bindings.
target_link_libraries(sortlast_compositing
  PUBLIC $<BUILD_INTERFACE:MPI::MPI_CXX>
         $<INSTALL_INTERFACE:$<IF:$<TARGET_EXISTS:MPI::MPI_CXX>,MPI::MPI_CXX,MPI::MPI_C>>
  PRIVATE $<BUILD_INTERFACE:sortlast_warnings>)
target_compile_definitions(sortlast_compositing PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)

# The layers' names, by which the other libraries, the apps and the tests link it.
add_library(sortlast_image ALIAS sortlast_compositing)
add_library(sortlast_comm ALIAS sortlast_compositing)
add_library(sortlast_composite ALIAS sortlast_compositing)

# image
target_sources(sortlast_compositing PRIVATE image/pixel.cpp)

# comm
target_sources(sortlast_compositing PRIVATE comm/agreement.cpp comm/communicator.cpp comm/mpi_communicator.cpp)

# composite and schedule
target_sources(sortlast_compositing PRIVATE
  composite/method.cpp
  composite/statistics.cpp
  composite/compositor.cpp
  composite/fault_injection.cpp
  composite/serial_reference.cpp
  composite/simulator.cpp
  composite/network_model.cpp
  schedule/schedule.cpp
  schedule/halves_schedule.cpp
  schedule/interleaved_schedule.cpp
  schedule/radix_k_schedule.cpp
  schedule/rank_plan.cpp
  schedule/content_parts.cpp
)

# the public C++ and C APIs (include/sortlast/sortlast.hpp, sortlast.h)
target_sources(sortlast_compositing PRIVATE
  api/compositor_api.cpp
  api/c_api.cpp
  api/option_table.cpp
)

if(SORTLAST_BUILD_RENDER)
  add_subdirectory(io)
  add_subdirectory(volume)
  add_subdirectory(partition)
  add_subdirectory(render)
  add_subdirectory(annotate)
  add_subdirectory(pipeline)
endif()
if(SORTLAST_BUILD_VIEW)
  add_subdirectory(view)
endif()
