# Robustness: malformed messages, bad inputs, failing ranks, large messages, and the fuzz targets'
# inputs replayed in ordinary builds (and so under the asan preset). See docs/robustness.md.
sortlast_add_unit_test(wire_robustness_test wire_robustness_test.cpp)
target_link_libraries(wire_robustness_test PRIVATE sortlast_composite)
target_include_directories(wire_robustness_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

sortlast_add_unit_test(volume_robustness_test volume_robustness_test.cpp)
target_link_libraries(volume_robustness_test PRIVATE sortlast_volume ZLIB::ZLIB)

sortlast_add_mpi_test(large_message_mpi_test RANKS 2 3 4 SOURCES large_message_mpi_test.cpp)
target_link_libraries(large_message_mpi_test PRIVATE sortlast_composite)
target_include_directories(large_message_mpi_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The seed corpus of fuzz/ (made by the encoders) and the committed regression inputs, each run
# once through the fuzz target's code with this build's compiler and flags.
set(_fuzz ${PROJECT_SOURCE_DIR}/fuzz)
add_executable(sortlast_fuzz_seeds ${_fuzz}/make_seeds.cpp)
target_include_directories(sortlast_fuzz_seeds PRIVATE ${_fuzz} ${PROJECT_SOURCE_DIR}/tests/render)
target_link_libraries(sortlast_fuzz_seeds PRIVATE sortlast_composite sortlast_io ZLIB::ZLIB PkgConfig::LZ4 sortlast_warnings)
add_test(NAME fuzz_seeds COMMAND sortlast_fuzz_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)
set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds LABELS fuzz)
foreach(target_and_libs IN ITEMS "wire:sortlast_composite" "npy:sortlast_io" "nrrd:sortlast_volume"
                                 "nifti:sortlast_volume" "vti:sortlast_volume" "metaimage:sortlast_volume")
  string(REPLACE ":" ";" _parts ${target_and_libs})
  list(GET _parts 0 _name)
  list(GET _parts 1 _lib)
  add_executable(fuzz_replay_${_name} ${_fuzz}/fuzz_${_name}.cpp fuzz_replay_main.cpp)
  target_include_directories(fuzz_replay_${_name} PRIVATE ${_fuzz})
  target_link_libraries(fuzz_replay_${_name} PRIVATE ${_lib} sortlast_warnings)
  add_test(NAME fuzz_replay.${_name}
           COMMAND fuzz_replay_${_name} ${_fuzz}/regressions/${_name} ${CMAKE_CURRENT_BINARY_DIR}/seeds/${_name})
  set_tests_properties(fuzz_replay.${_name} PROPERTIES FIXTURES_REQUIRED fuzz_seeds LABELS fuzz TIMEOUT 300)
endforeach()

# Failing ranks, bad pixel values, sizes that differ across ranks and a large image, through the
# command line (Python with NumPy drives mpirun; a timeout in the driver, never in the program).
string(REPLACE ";" " " _mpirun "${SORTLAST_MPIRUN}")
add_test(NAME robustness.cli
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_robustness_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
set_tests_properties(robustness.cli PROPERTIES TIMEOUT 900 LABELS "mpi;mpi_small")
# One of the longest tests (about a minute; see tests/cli/CMakeLists.txt for why COST is set).
set_tests_properties(robustness.cli PROPERTIES COST 60)
