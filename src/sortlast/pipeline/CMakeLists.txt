# The frame loop as a library layer (between render/ + composite/ and the APIs): the caller's
# bricks and their ghost exchange, the frame loop, the statistics of a run.
add_library(sortlast_pipeline brick_layout.cpp scene_bricks.cpp frame_statistics.cpp value_histogram.cpp frame_legend.cpp)
set_target_properties(sortlast_pipeline PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(sortlast_pipeline
  PUBLIC sortlast_render sortlast_composite sortlast_io sortlast_annotate nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:sortlast_warnings>)

# The public rendering API (include/sortlast/render.hpp and the sl_renderer_* functions of
# sortlast.h) over it: sortlast::renderer, installed and exported with the static libraries
# under it (cmake/install.cmake).
add_library(sortlast_renderer ../api/renderer_api.cpp ../api/c_renderer.cpp ../api/settings_table.cpp)
add_library(sortlast::renderer ALIAS sortlast_renderer)
set_target_properties(sortlast_renderer PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME renderer)
target_link_libraries(sortlast_renderer
  PUBLIC sortlast_compositing
  PRIVATE sortlast_pipeline $<BUILD_INTERFACE:sortlast_warnings>)
target_compile_definitions(sortlast_renderer PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
