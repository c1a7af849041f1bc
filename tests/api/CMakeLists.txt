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

# Calls on which the ranks disagree, or one rank's input is bad: refused on every rank alike.
add_executable(api_agreement_c ${CMAKE_CURRENT_SOURCE_DIR}/agreement_c.c)
set_target_properties(api_agreement_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(api_agreement_c PRIVATE sortlast::sortlast sortlast_warnings)
add_executable(api_agreement_cpp ${CMAKE_CURRENT_SOURCE_DIR}/agreement_test.cpp)
target_link_libraries(api_agreement_cpp PRIVATE sortlast::sortlast sortlast_warnings)
target_include_directories(api_agreement_cpp PRIVATE ${PROJECT_SOURCE_DIR}/tests)
foreach(p 2 3 4 5)
  foreach(lang c cpp)
    add_test(NAME api.agreement_${lang}.np${p} COMMAND ${SORTLAST_MPIRUN} -n ${p} $<TARGET_FILE:api_agreement_${lang}>)
    set_tests_properties(api.agreement_${lang}.np${p} PROPERTIES TIMEOUT 60 LABELS "mpi;mpi_small")
  endforeach()
endforeach()

# The options beyond the method (radix, remainder, wire, kept distributed) and the statistics, in
# C++ and C: each changes what it should; bad values are refused on every rank alike.
add_executable(api_options_cpp ${CMAKE_CURRENT_SOURCE_DIR}/options_test.cpp)
target_link_libraries(api_options_cpp PRIVATE sortlast::sortlast sortlast_warnings)
add_executable(api_options_c ${CMAKE_CURRENT_SOURCE_DIR}/options_c.c)
set_target_properties(api_options_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(api_options_c PRIVATE sortlast::sortlast m sortlast_warnings)
foreach(p 2 3 4 5)
  foreach(lang c cpp)
    add_test(NAME api.options_${lang}.np${p} COMMAND ${SORTLAST_MPIRUN} -n ${p} $<TARGET_FILE:api_options_${lang}>)
    set_tests_properties(api.options_${lang}.np${p} PROPERTIES TIMEOUT 120 LABELS "mpi;mpi_small")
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
  set_tests_properties(api.embed_${mode} PROPERTIES TIMEOUT 1800 LABELS mpi)
endforeach()
# Each builds a project of its own, so ctest -j starts them first (see tests/cli/CMakeLists.txt).
set_tests_properties(api.embed_install api.embed_subdirectory PROPERTIES COST 60)

# The Python package (pip install . into a venv here, then pytest under mpirun), when the Python
# of SORTLAST_PYTHON has venv, NumPy, mpi4py and pytest (Debian's python3-venv, python3-numpy,
# python3-mpi4py, python3-pytest).
set(SORTLAST_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with NumPy for the command-line tests")
execute_process(COMMAND ${SORTLAST_PYTHON} -c "import venv, ensurepip, numpy, mpi4py, pytest"
                RESULT_VARIABLE _python_ready OUTPUT_QUIET ERROR_QUIET)
if(_python_ready EQUAL 0)
  # One pip install (the fixture), then pytest runs on the installed package.
  set(_py ${CMAKE_CURRENT_SOURCE_DIR}/python_test.sh)
  set(_py_work ${CMAKE_CURRENT_BINARY_DIR}/python)
  add_test(NAME api.python_install COMMAND ${_py} install ${SORTLAST_PYTHON} ${PROJECT_SOURCE_DIR} ${_py_work})
  set_tests_properties(api.python_install PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 FIXTURES_SETUP sortlast_python
                       RESOURCE_LOCK sortlast_python_venv COST 60)
  add_test(NAME api.python.np4 COMMAND ${_py} run ${PROJECT_SOURCE_DIR} ${_py_work} 4 python/tests ${SORTLAST_MPIRUN})
  set_tests_properties(api.python.np4 PROPERTIES TIMEOUT 300 LABELS mpi FIXTURES_REQUIRED sortlast_python)
  # The calls on which the ranks disagree (python/tests/test_agreement.py), at each process count.
  foreach(p 2 3 5)
    add_test(NAME api.python_agreement.np${p}
             COMMAND ${_py} run ${PROJECT_SOURCE_DIR} ${_py_work} ${p} python/tests/test_agreement.py ${SORTLAST_MPIRUN})
    set_tests_properties(api.python_agreement.np${p} PROPERTIES TIMEOUT 300 LABELS "mpi;mpi_small"
                         FIXTURES_REQUIRED sortlast_python)
  endforeach()
  # The options, kept-distributed pieces and statistics (python/tests/test_options.py).
  foreach(p 2 3 5)
    add_test(NAME api.python_options.np${p}
             COMMAND ${_py} run ${PROJECT_SOURCE_DIR} ${_py_work} ${p} python/tests/test_options.py ${SORTLAST_MPIRUN})
    set_tests_properties(api.python_options.np${p} PROPERTIES TIMEOUT 300 LABELS "mpi;mpi_small"
                         FIXTURES_REQUIRED sortlast_python)
  endforeach()
else()
  message(STATUS "Python tests not registered: ${SORTLAST_PYTHON} lacks one of venv, ensurepip, numpy, mpi4py, pytest")
endif()

# The smallest programs of docs/library.md, in-tree with the project's warnings; and the check
# that the document shows them as they are.
foreach(lang c cpp)
  if(lang STREQUAL "c")
    add_executable(api_minimal_c ${_embed}/minimal.c)
    set_target_properties(api_minimal_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  else()
    add_executable(api_minimal_cpp ${_embed}/minimal.cpp)
  endif()
  target_link_libraries(api_minimal_${lang} PRIVATE sortlast::sortlast sortlast_warnings)
  add_test(NAME api.minimal_${lang}.np3 COMMAND ${SORTLAST_MPIRUN} -n 3 $<TARGET_FILE:api_minimal_${lang}>)
  set_tests_properties(api.minimal_${lang}.np3 PROPERTIES TIMEOUT 120 LABELS "mpi;mpi_small")
endforeach()
set(SORTLAST_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with NumPy for the command-line tests")
add_test(NAME api.docs_examples
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_examples.py ${PROJECT_SOURCE_DIR}/docs/library.md
                 ${PROJECT_SOURCE_DIR} 4)
add_test(NAME api.readme_example
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_examples.py ${PROJECT_SOURCE_DIR}/README.md
                 ${PROJECT_SOURCE_DIR} 1)

# What the agreement check costs a frame (run by hand: mpirun -n 2 api_agreement_cost 1000 8).
add_executable(api_agreement_cost ${CMAKE_CURRENT_SOURCE_DIR}/agreement_cost.cpp)
target_link_libraries(api_agreement_cost PRIVATE sortlast::sortlast sortlast_warnings)
