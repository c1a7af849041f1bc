# The viewer's server side: message validation (no sockets), and the whole server path end to
# end over loopback with a synthetic frame source in place of the ranks.
sortlast_add_unit_test(view_messages_test messages_test.cpp transfer_points_test.cpp)
target_link_libraries(view_messages_test PRIVATE sortlast_view)

find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
add_library(view_synthetic_frames STATIC synthetic_frames.cpp)
target_link_libraries(view_synthetic_frames PUBLIC sortlast_view PRIVATE sortlast_warnings)

sortlast_add_unit_test(view_server_test view_server_test.cpp)
target_link_libraries(view_server_test PRIVATE view_synthetic_frames Boost::headers Threads::Threads)

# Not installed: the page in a browser without MPI.
add_executable(view_test_server view_test_server.cpp)
target_link_libraries(view_test_server PRIVATE view_synthetic_frames sortlast_warnings)

# The page in headless Chromium through Selenium (Debian's chromium, chromium-driver,
# python3-selenium); skipped (exit 77) when they are missing.
set(SORTLAST_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with NumPy for the command-line tests")
add_test(NAME view.browser
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_view_browser.py
                 --server $<TARGET_FILE:view_test_server>)
set_tests_properties(view.browser PROPERTIES TIMEOUT 180 LABELS browser SKIP_RETURN_CODE 77)

# The same page against real ranks: `mpirun -n 2 sortlast view` on a small synthetic volume, its
# full frames compared with `sortlast render`, and SIGINT to mpirun ending every rank.
if(TARGET sortlast)
  string(REPLACE ";" " " _mpirun "${SORTLAST_MPIRUN}")
  add_test(NAME view.browser_ranks
           COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_view_browser.py
                   --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
  set_tests_properties(view.browser_ranks PROPERTIES TIMEOUT 600 LABELS "browser;mpi" SKIP_RETURN_CODE 77)
  # The command without a browser: bad input, idle ranks, signals.
  add_test(NAME view.command
           COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_view_command.py
                   --sortlast $<TARGET_FILE:sortlast> --mpirun "${_mpirun}")
  set_tests_properties(view.command PROPERTIES TIMEOUT 600 LABELS mpi)
  # Both check that every rank exits 0 before mpirun's SIGKILL, which comes 2 s after SIGINT to
  # mpirun (1 s to its SIGTERM, 1 s more). Under AddressSanitizer a rank exits 0.36 s after its
  # SIGTERM; on 2 cores shared with other MPI tests, whose ranks spin while they wait, a rank
  # missed the SIGKILL twice (2026-12-18 beside each other, 2026-12-25 beside icet.* at P = 3
  # and 4, both in asan-mpi). So they run alone.
  set_tests_properties(view.browser_ranks view.command PROPERTIES RUN_SERIAL TRUE)
endif()
