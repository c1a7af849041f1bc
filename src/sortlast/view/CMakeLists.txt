# Rank 0's side of `sortlast view`: the page's messages (messages.cpp, no sockets), the frame
# images, and the HTTP and WebSocket server (view_server.cpp, the one file that includes
# Boost.Beast). The page's files are embedded into the library at build time, so the installed
# command needs no share/ folder beside it and no request can name a file on disk.
find_package(Boost 1.74 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
find_package(Threads REQUIRED)

set(_page_files
  ${CMAKE_CURRENT_SOURCE_DIR}/page/index.html
  ${CMAKE_CURRENT_SOURCE_DIR}/page/viewer.js
  ${CMAKE_CURRENT_SOURCE_DIR}/page/viewer.css)
set(_page_cpp ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp)
add_custom_command(
  OUTPUT ${_page_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${_page_cpp} "-DFILES=${_page_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${_page_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  COMMENT "Embedding the viewer's page"
  VERBATIM)

add_library(sortlast_view messages.cpp request_mailbox.cpp frame_image.cpp transfer_points.cpp view_server.cpp
  ${_page_cpp})
target_link_libraries(sortlast_view
  PUBLIC sortlast_image sortlast_render sortlast_renderer nlohmann_json::nlohmann_json
  PRIVATE sortlast_io Boost::headers PkgConfig::TURBOJPEG Threads::Threads sortlast_warnings)
target_include_directories(sortlast_view PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)

# The frame loop of `sortlast view` that every rank runs, over the library's Renderer: the one
# part of view/ that speaks MPI (through the comm layer) and renders.
add_library(sortlast_view_session view_session.cpp)
target_link_libraries(sortlast_view_session
  PUBLIC sortlast_view sortlast_renderer
  PRIVATE sortlast_io sortlast_composite sortlast_render sortlast_warnings)
target_compile_definitions(sortlast_view_session PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
