add_executable(sortlast main.cpp composite_command.cpp options_command.cpp render_command.cpp simulate_command.cpp)
target_link_libraries(sortlast PRIVATE sortlast_composite sortlast_io sortlast_render sortlast_pipeline sortlast_renderer CLI11::CLI11
                                       fmt::fmt nlohmann_json::nlohmann_json sortlast_warnings)
# `sortlast view` when the viewer's server is built (SORTLAST_BUILD_VIEW).
if(SORTLAST_BUILD_VIEW)
  target_sources(sortlast PRIVATE view_command.cpp)
  target_link_libraries(sortlast PRIVATE sortlast_view_session)
  target_compile_definitions(sortlast PRIVATE SORTLAST_WITH_VIEW=1)
endif()
