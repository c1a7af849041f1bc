# sortlast as IceT (src/icet/, docs/icet.md), tested against IceT itself and against ParaView:
#   icet.client.npP      tests/icet/icet_client.cpp, built against Debian's IceT, run on stock IceT
#                        and under sortlast-icet-run: every rank's results must be the same
#   icet.errors.npP      the same client's refusals under sortlast-icet-run: an IceT error on every
#                        rank, no hang
#   icet.peer            bench/icet_peer built against IceT and against sortlast's libraries: the
#                        same images for every strategy
#   icet.paraview        pvbatch scenes (tests/icet/pv_scene.py) on stock IceT and under
#                        sortlast-icet-run at P = 2, 3, 4: the same screenshots, and sortlast's
#                        libraries loaded on every rank (/proc/self/maps)
string(REPLACE ";" " " _mpirun "${SORTLAST_MPIRUN}")
set(_run $<TARGET_FILE_DIR:sortlast>/sortlast-icet-run)

add_executable(icet_client icet_client.cpp)
target_include_directories(icet_client SYSTEM PRIVATE ${SORTLAST_ICET_INCLUDE_DIR})
target_link_libraries(icet_client PRIVATE ${SORTLAST_ICET_MPI_LIBRARY} ${SORTLAST_ICET_CORE_LIBRARY} MPI::MPI_CXX
                                          ${CMAKE_DL_LIBS} sortlast_warnings)
add_dependencies(icet_client sortlast_icet_core sortlast_icet_mpi)

foreach(p 1 2 3 4)
  add_test(NAME icet.client.np${p}
           COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_icet_client.py --client $<TARGET_FILE:icet_client>
                   --run ${_run} --mpirun "${_mpirun}" --ranks ${p})
  set_tests_properties(icet.client.np${p} PROPERTIES TIMEOUT 300 LABELS "mpi;icet")
  add_test(NAME icet.errors.np${p}
           COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_icet_client.py --client $<TARGET_FILE:icet_client>
                   --run ${_run} --mpirun "${_mpirun}" --ranks ${p} --errors)
  set_tests_properties(icet.errors.np${p} PROPERTIES TIMEOUT 300 LABELS "mpi;icet")
endforeach()

if(SORTLAST_BUILD_BENCHMARKS)
  add_test(NAME icet.peer
           COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_icet_peer.py --stock $<TARGET_FILE:icet_peer>
                   --sortlast $<TARGET_FILE:icet_peer_sortlast> --run ${_run} --render $<TARGET_FILE:sortlast>
                   --mpirun "${_mpirun}")
  set_tests_properties(icet.peer PROPERTIES TIMEOUT 600 LABELS "mpi;icet")
endif()

find_program(SORTLAST_PVBATCH pvbatch)
find_program(SORTLAST_XVFB Xvfb)
if(SORTLAST_PVBATCH AND SORTLAST_XVFB)
  add_test(NAME icet.paraview
           COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_paraview.py --pvbatch ${SORTLAST_PVBATCH}
                   --xvfb ${SORTLAST_XVFB} --run ${_run} --mpirun "${_mpirun}" --ranks 2,3,4
                   --icet-dir ${CMAKE_BINARY_DIR}/icet)
  set_tests_properties(icet.paraview PROPERTIES TIMEOUT 1200 LABELS "mpi;icet" COST 120)
else()
  message(STATUS "pvbatch or Xvfb not found: the ParaView test of sortlast's IceT libraries is not run "
                 "(Debian's paraview, python3-paraview and xvfb)")
endif()
