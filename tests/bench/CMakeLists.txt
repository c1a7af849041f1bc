# Smoke test of the paper sweep (bench/paper_sweep.py): the smallest case, the synthetic cube at
# 384x384 on 2 and 4 ranks, one repetition, with the IceT peer when it was built. It checks that the
# CSV has every column and one row per case and method; it asserts nothing about time.
set(SORTLAST_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with NumPy for the command-line tests")
add_test(NAME bench.paper_sweep_smoke
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_smoke_test.py
                 --sweep ${PROJECT_SOURCE_DIR}/bench/paper_sweep.py
                 --sortlast $<TARGET_FILE:sortlast>
                 --icet-peer ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/icet_peer
                 --out ${CMAKE_CURRENT_BINARY_DIR}/paper_sweep_smoke)
set_tests_properties(bench.paper_sweep_smoke PROPERTIES TIMEOUT 900 LABELS mpi)

# The compositing lower bound (bench/compositing_bound.py) on hand-made cases: bytes against its formula.
add_test(NAME bench.compositing_bound COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compositing_bound_test.py)
