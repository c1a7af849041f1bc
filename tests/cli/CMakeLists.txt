# End-to-end tests of the command line, driven by Python with NumPy (Debian's python3-numpy).
set(SORTLAST_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with NumPy for the command-line tests")
string(REPLACE ";" " " _mpirun "${SORTLAST_MPIRUN}")
add_test(NAME cli.composite
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_composite_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
set_tests_properties(cli.composite PROPERTIES TIMEOUT 600 LABELS mpi)
add_test(NAME cli.simulate_equals_mpi
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_simulate_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
set_tests_properties(cli.simulate_equals_mpi PROPERTIES TIMEOUT 600 LABELS mpi)
add_test(NAME cli.depth
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_depth_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
set_tests_properties(cli.depth PROPERTIES TIMEOUT 600 LABELS mpi)
add_test(NAME cli.render_frames
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_render_frames_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
set_tests_properties(cli.render_frames PROPERTIES TIMEOUT 600 LABELS mpi)
# The same voxels from VTK's own .vti and MetaImage writers and from a raw file render alike at 2
# and 3 ranks (Python's VTK from python3-paraview; the test fails without it).
add_test(NAME cli.volume_formats
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_volume_formats_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
set_tests_properties(cli.volume_formats PROPERTIES TIMEOUT 900 LABELS mpi COST 60)
# The longest tests of this folder (about a minute each, more under the sanitizers): a clean build
# has no timings yet, so ctest -j starts them first only when told their cost.
set_tests_properties(cli.composite cli.depth cli.render_frames PROPERTIES COST 60)
# More ray-casting threads than the cores mpirun bound a rank to: one warning from rank 0 naming
# the remedy (--bind-to core binds each rank to one core wherever the test runs); none when the
# threads fit.
add_test(NAME cli.threads_exceed_cores_warning
         COMMAND ${SORTLAST_MPIRUN} --bind-to core -n 2 $<TARGET_FILE:sortlast> render --volume cube:24x20x16
                 --size 32 --threads 2 --out "" --quiet)
set_tests_properties(cli.threads_exceed_cores_warning PROPERTIES LABELS mpi TIMEOUT 120
  PASS_REGULAR_EXPRESSION "sortlast render: warning: --threads 2 on a rank bound to fewer cores \\(rank 0 has 1\\)")
add_test(NAME cli.threads_within_cores_no_warning
         COMMAND ${SORTLAST_MPIRUN} --bind-to core -n 2 $<TARGET_FILE:sortlast> render --volume cube:24x20x16
                 --size 32 --threads 1 --out "" --quiet)
set_tests_properties(cli.threads_within_cores_no_warning PROPERTIES LABELS mpi TIMEOUT 120 FAIL_REGULAR_EXPRESSION "warning")
# The settings table in every command, and docs/options.md as its one listing.
add_test(NAME cli.options
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_options_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --docs ${PROJECT_SOURCE_DIR}/docs/options.md)
# Labelled mpi: the command starts MPI, whose own allocations the leak checker of the asan preset
# would report (the asan-mpi preset runs it without leak detection, as every MPI test).
set_tests_properties(cli.options PROPERTIES TIMEOUT 300 LABELS mpi)
# HDF5 volumes through the command (h5py writes them): the same image as the raw file of the same
# voxels, collective and independent.
add_test(NAME cli.hdf5
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_hdf5_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
set_tests_properties(cli.hdf5 PROPERTIES TIMEOUT 300 LABELS mpi)
# What is shown and how it is coloured (clip box and planes, gradient opacity, range, legend) and
# time series (--steps), each against a render without it or of one step alone.
add_test(NAME cli.data_controls
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_data_controls_cli.py
                 --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
set_tests_properties(cli.data_controls PROPERTIES TIMEOUT 600 LABELS mpi COST 60)
