# Rendering: cameras, transfer functions, ray casting of a brick into a subimage.
# sortlast_render is what the apps link; it brings the volume and partition layers along.
# The SIMD ray caster (raycast_simd.cpp) is written with Google Highway (Debian: libhwy-dev),
# compiled for several instruction sets and dispatched at run time (found in the top CMakeLists).
add_library(sortlast_render camera.cpp transfer_function.cpp paraview_preset.cpp legend_colours.cpp raycast.cpp raycast_simd.cpp threads.cpp)
target_link_libraries(sortlast_render
  PUBLIC sortlast_partition sortlast_volume sortlast_image
  PRIVATE hwy::hwy nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX $<BUILD_INTERFACE:sortlast_warnings>)
