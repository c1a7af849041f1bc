# Volumes, partitioning and rendering: unit tests, and MPI tests of the whole pipeline.
sortlast_add_unit_test(volume_reader_test volume_reader_test.cpp)
target_link_libraries(volume_reader_test PRIVATE sortlast_render ZLIB::ZLIB)

# The .vti and MetaImage readers (vti_files.hpp writes the .vti files, with zlib and liblz4).
sortlast_add_unit_test(volume_formats_test volume_formats_test.cpp)
target_link_libraries(volume_formats_test PRIVATE sortlast_volume ZLIB::ZLIB PkgConfig::LZ4)

sortlast_add_unit_test(partition_test partition_test.cpp)
target_link_libraries(partition_test PRIVATE sortlast_render)

sortlast_add_unit_test(render_test render_test.cpp)
target_link_libraries(render_test PRIVATE sortlast_render)

sortlast_add_mpi_test(render_mpi_test RANKS 1 2 4 8 16 SOURCES render_mpi_test.cpp)
target_link_libraries(render_mpi_test PRIVATE sortlast_render sortlast_composite)

sortlast_add_mpi_test(read_partition_mpi_test RANKS 1 2 3 4 5 6 7 8 SOURCES read_partition_mpi_test.cpp)
target_link_libraries(read_partition_mpi_test PRIVATE sortlast_partition ZLIB::ZLIB PkgConfig::LZ4)

# The command on bad input, on several ranks: one clear error, non-zero exit, no hang.
if(TARGET sortlast)
  foreach(p IN ITEMS 4)
    add_test(NAME render_cli_test.np${p}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_cli_test.sh ${p} ${SORTLAST_MPIRUN} -- $<TARGET_FILE:sortlast>)
    set_tests_properties(render_cli_test.np${p} PROPERTIES TIMEOUT 300 LABELS mpi)
  endforeach()
endif()

sortlast_add_unit_test(render_threads_test render_threads_test.cpp)
target_link_libraries(render_threads_test PRIVATE sortlast_render)

sortlast_add_unit_test(compact_voxels_test compact_voxels_test.cpp)
target_link_libraries(compact_voxels_test PRIVATE sortlast_render)

sortlast_add_unit_test(render_simd_test render_simd_test.cpp)
target_link_libraries(render_simd_test PRIVATE sortlast_render)

# ParaView presets: against VTK's values (paraview_preset_reference.hpp, from the script beside
# it), and against ParaView itself (its shipped presets in, our exports back into ParaView).
sortlast_add_unit_test(paraview_preset_test paraview_preset_test.cpp)
target_link_libraries(paraview_preset_test PRIVATE sortlast_render nlohmann_json::nlohmann_json)
set(SORTLAST_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with NumPy for the command-line tests")
add_test(NAME paraview_preset_paraview_test
         COMMAND ${SORTLAST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/paraview_preset_paraview_test.py
                 $<TARGET_FILE:paraview_preset_test> ${CMAKE_CURRENT_BINARY_DIR}/paraview_presets)
set_tests_properties(paraview_preset_paraview_test PROPERTIES TIMEOUT 300)
# HDF5 datasets: the reader on files written with HDF5's C library, and every rank's hyperslab
# (collective through MPI-IO, and independent) against the serial read.
sortlast_add_unit_test(hdf5_reader_test hdf5_reader_test.cpp)
target_link_libraries(hdf5_reader_test PRIVATE sortlast_render HDF5::HDF5)
sortlast_add_mpi_test(hdf5_read_mpi_test RANKS 1 2 3 SOURCES hdf5_read_mpi_test.cpp)
target_link_libraries(hdf5_read_mpi_test PRIVATE sortlast_partition HDF5::HDF5)
target_compile_definitions(hdf5_reader_test PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
target_compile_definitions(hdf5_read_mpi_test PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
sortlast_add_unit_test(render_controls_test render_controls_test.cpp)
target_link_libraries(render_controls_test PRIVATE sortlast_render)
