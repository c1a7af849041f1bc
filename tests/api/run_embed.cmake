# Builds examples/embed as a project of its own and runs its programs: cmake -DMODE=install|subdirectory
# -DSOURCE_DIR=<sortlast> -DBUILD_DIR=<sortlast build> -DWORK_DIR=<scratch> -DMPIRUN="<mpirun ...>" -P run_embed.cmake
# install: `cmake --install` of BUILD_DIR into WORK_DIR/prefix, then find_package(sortlast) from there.
# subdirectory: the example builds sortlast's sources with add_subdirectory.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " line "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${line}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR}/prefix ${WORK_DIR}/build ${WORK_DIR}/build-c-only)
set(configure ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/embed -B ${WORK_DIR}/build -G Ninja -DCMAKE_BUILD_TYPE=Release)
if(COMPILER_LAUNCHER)
  list(APPEND configure -DCMAKE_C_COMPILER_LAUNCHER=${COMPILER_LAUNCHER} -DCMAKE_CXX_COMPILER_LAUNCHER=${COMPILER_LAUNCHER})
endif()
if(MODE STREQUAL "install")
  run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
  foreach(f include/sortlast/sortlast.h include/sortlast/sortlast.hpp include/sortlast/render.hpp
            lib/cmake/sortlast/sortlastConfig.cmake lib/cmake/sortlast/sortlastConfigVersion.cmake
            lib/cmake/sortlast/sortlastRendererTargets.cmake)
    if(NOT EXISTS ${WORK_DIR}/prefix/${f})
      message(FATAL_ERROR "the install has no ${f}")
    endif()
  endforeach()
  # Only the public headers are installed.
  file(GLOB_RECURSE headers RELATIVE ${WORK_DIR}/prefix/include ${WORK_DIR}/prefix/include/*)
  list(SORT headers)
  if(NOT headers STREQUAL "sortlast/render.hpp;sortlast/sortlast.h;sortlast/sortlast.hpp")
    message(FATAL_ERROR "installed headers are ${headers}, not just sortlast/render.hpp, sortlast.h and sortlast.hpp")
  endif()
  run(${configure} -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
  # The C program alone in a project without C++.
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/embed/c_only -B ${WORK_DIR}/build-c-only -G Ninja
      -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
  run(${CMAKE_COMMAND} --build ${WORK_DIR}/build-c-only)
  separate_arguments(mpirun UNIX_COMMAND "${MPIRUN}")
  run(${mpirun} -n 4 ${WORK_DIR}/build-c-only/embed_c)
elseif(MODE STREQUAL "subdirectory")
  run(${configure} -DSORTLAST_SOURCE_DIR=${SOURCE_DIR})
else()
  message(FATAL_ERROR "MODE must be install or subdirectory, not '${MODE}'")
endif()
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build -j2)
separate_arguments(mpirun UNIX_COMMAND "${MPIRUN}")
foreach(p 4 3)
  foreach(program embed_c embed_cpp minimal_c minimal_cpp)
    run(${mpirun} -n ${p} ${WORK_DIR}/build/${program})
  endforeach()
endforeach()
# The renderer: a frame that is not blank, on 2 ranks and on 1.
foreach(p 2 1)
  run(${mpirun} -n ${p} ${WORK_DIR}/build/render_cpp)
endforeach()
message(STATUS "examples/embed (${MODE}): built and ran embed_c, embed_cpp, minimal_c and minimal_cpp on 4 and 3 ranks, "
               "render_cpp on 2 and 1")
