# The public APIs (include/sortlast/): the examples of examples/embed built here against the
# library target and run on a split communicator; the same examples built as a project of their
# own against an installed prefix and through add_subdirectory (run_embed.cmake); and the Python
# package (python/).
set(_embed ${PROJECT_SOURCE_DIR}/examples/embed)
add_executable(api_c_test ${_embed}/embed.c)
set_target_properties(api_c_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(api_c_test PRIVATE sortlast::sortlast m sortlast_warnings)
add_executable(api_cpp_test ${_embed}/embed.cpp)
target_link_libraries(api_cpp_test PRIVATE sortlast::sortlast sortlast_warnings)
foreach(p 2 3 4 5)
  foreach(lang c cpp)
    add_test(NAME api.${lang}.np${p} COMMAND ${SORTLAST_MPIRUN} -n ${p} $<TARGET_FILE:api_${lang}_test>)
    set_tests_properties(api.${lang}.np${p} PROPERTIES TIMEOUT 120 LABELS "mpi;mpi_small")
  endforeach()
endforeach()

# examples/embed as a project of its own: against `cmake --install` into a prefix in this build
# tree (find_package), and with sortlast's sources (add_subdirectory). Each configures, builds and
# runs both programs under mpirun.
string(REPLACE ";" " " _mpirun "${SORTLAST_MPIRUN}")
foreach(mode install subdirectory)
  add_test(NAME api.embed_${mode}
           COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/embed_${mode} -DMPIRUN=${_mpirun}
                   -DCOMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_embed.cmake)
  set_tests_properties(api.embed_${mode} PROPERTIES TIMEOUT 900 LABELS mpi)
endforeach()
