find_package(GTest REQUIRED)
include(GoogleTest)

# mpirun as the tests need it: oversubscribed (this machine has 2 cores), as root when root.
set(SORTLAST_MPIRUN ${MPIEXEC_EXECUTABLE} --oversubscribe)
execute_process(COMMAND id -u OUTPUT_VARIABLE _uid OUTPUT_STRIP_TRAILING_WHITESPACE)
if(_uid STREQUAL "0")
  list(APPEND SORTLAST_MPIRUN --allow-run-as-root)
endif()

# A serial GoogleTest program, one CTest entry per test case.
function(sortlast_add_unit_test target)
  add_executable(${target} ${ARGN})
  target_link_libraries(${target} PRIVATE GTest::gtest_main sortlast_warnings)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60)
endfunction()

# An MPI GoogleTest program (its main is tests/mpi_main.cpp), run once per process count.
function(sortlast_add_mpi_test target)
  cmake_parse_arguments(ARG "" "" "RANKS;SOURCES" ${ARGN})
  add_executable(${target} ${ARG_SOURCES} ${PROJECT_SOURCE_DIR}/tests/mpi_main.cpp)
  target_link_libraries(${target} PRIVATE GTest::gtest sortlast_comm MPI::MPI_CXX sortlast_warnings)
  foreach(p IN LISTS ARG_RANKS)
    add_test(NAME ${target}.np${p}
             COMMAND ${SORTLAST_MPIRUN} -n ${p} $<TARGET_FILE:${target}>)
    # mpi_small (P <= 4) is what the asan preset runs; mpi_large is left to the plain build.
    if(p GREATER 4)
      set(_size mpi_large)
    else()
      set(_size mpi_small)
    endif()
    set_tests_properties(${target}.np${p} PROPERTIES TIMEOUT 300 LABELS "mpi;${_size}")
  endforeach()
endfunction()

add_subdirectory(image)
add_subdirectory(encode)
add_subdirectory(composite)
add_subdirectory(io)
add_subdirectory(render)
add_subdirectory(pipeline)
add_subdirectory(cli)
add_subdirectory(bench)
add_subdirectory(robustness)
add_subdirectory(api)
if(SORTLAST_BUILD_VIEW)
  add_subdirectory(view)
endif()
