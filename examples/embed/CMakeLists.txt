# A program that embeds sortlast, as a project of its own: by default against an installed
# sortlast (cmake -DCMAKE_PREFIX_PATH=<prefix>), or built together with sortlast's sources
# (cmake -DSORTLAST_SOURCE_DIR=<sortlast checkout>). Run with mpirun -n 4 embed_c (and embed_cpp,
# and mpirun -n 2 render_cpp).
cmake_minimum_required(VERSION 3.25)
project(sortlast_embed LANGUAGES C CXX)

set(SORTLAST_SOURCE_DIR "" CACHE PATH "sortlast's source tree, built with this project; empty: the installed package")
option(EMBED_RENDER "Also build render_cpp, which renders through sortlast::renderer" ON)
if(SORTLAST_SOURCE_DIR)
  if(EMBED_RENDER)
    set(SORTLAST_BUILD_RENDER ON)  # the renderer's libraries, without the viewer's server
    set(SORTLAST_BUILD_VIEW OFF)
  endif()
  add_subdirectory(${SORTLAST_SOURCE_DIR} sortlast)
elseif(EMBED_RENDER)
  find_package(sortlast CONFIG REQUIRED COMPONENTS renderer)
else()
  find_package(sortlast CONFIG REQUIRED)
endif()

add_executable(embed_c embed.c)
set_target_properties(embed_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(embed_c PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(embed_c PRIVATE sortlast::sortlast m)

add_executable(embed_cpp embed.cpp)
set_target_properties(embed_cpp PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON)
target_compile_options(embed_cpp PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(embed_cpp PRIVATE sortlast::sortlast)

# The smallest complete programs, as docs/library.md shows them.
add_executable(minimal_c minimal.c)
set_target_properties(minimal_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(minimal_c PRIVATE sortlast::sortlast)
add_executable(minimal_cpp minimal.cpp)
set_target_properties(minimal_cpp PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON)
target_link_libraries(minimal_cpp PRIVATE sortlast::sortlast)

# The rendering API (sortlast/render.hpp): a synthetic volume rendered on the ranks.
if(EMBED_RENDER)
  add_executable(render_cpp render.cpp)
  set_target_properties(render_cpp PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON)
  target_compile_options(render_cpp PRIVATE -Wall -Wextra -pedantic -Werror)
  target_link_libraries(render_cpp PRIVATE sortlast::renderer)
endif()
