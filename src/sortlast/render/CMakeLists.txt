# Rendering: cameras, transfer functions, ray casting of a brick into a subimage.
# sortlast_render is what the apps link; it brings the volume and partition layers along.
add_library(sortlast_render camera.cpp transfer_function.cpp raycast.cpp threads.cpp)
target_link_libraries(sortlast_render
  PUBLIC sortlast_partition sortlast_volume sortlast_image
  PRIVATE nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX sortlast_warnings)
