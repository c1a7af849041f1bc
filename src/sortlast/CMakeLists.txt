# One static library per layer; data flows volume -> partition -> render -> composite -> io.
# The compositing library (image, encode, schedule, composite, comm) knows nothing of volumes.

add_library(sortlast_image image/pixel.cpp)
target_include_directories(sortlast_image PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(sortlast_image PRIVATE sortlast_warnings)

add_library(sortlast_comm comm/communicator.cpp comm/mpi_communicator.cpp)
target_include_directories(sortlast_comm PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(sortlast_comm PRIVATE MPI::MPI_CXX sortlast_warnings)

add_library(sortlast_composite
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
  schedule/remainder.cpp
  schedule/rank_plan.cpp
)
target_link_libraries(sortlast_composite PUBLIC sortlast_image sortlast_comm PRIVATE sortlast_warnings)

add_subdirectory(io)
add_subdirectory(volume)
add_subdirectory(partition)
add_subdirectory(render)
