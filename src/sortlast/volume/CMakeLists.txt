# Volumes: file headers (VoxelLayout) from which a rank reads its brick in the file's compact voxel
# type (VoxelArray), whole-volume readers for the serial path (raw, NRRD, NIfTI-1, VolPack .den,
# VTK XML .vti, MetaImage .mha/.mhd), and synthetic volumes.
add_library(sortlast_volume
  volume.cpp
  voxel_type.cpp
  voxel_array.cpp
  file_bytes.cpp
  voxel_layout.cpp
  readers.cpp
  nrrd.cpp
  nifti.cpp
  vti.cpp
  metaimage.cpp
  synthetic.cpp
  load.cpp
)
target_include_directories(sortlast_volume PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
target_link_libraries(sortlast_volume PRIVATE ZLIB::ZLIB pugixml::pugixml PkgConfig::LZ4 $<BUILD_INTERFACE:sortlast_warnings>)
if(DEFINED SORTLAST_SOURCE_DATA_DIR)
  set_property(SOURCE load.cpp APPEND PROPERTY COMPILE_DEFINITIONS
               SORTLAST_SOURCE_DATA_DIR="${SORTLAST_SOURCE_DATA_DIR}")
endif()
# HDF5 datasets (hdf5.cpp), read through Debian's parallel HDF5 (libhdf5-openmpi-dev), whose header
# brings in <mpi.h> (MPI's C API alone): only hdf5.cpp includes it.
target_sources(sortlast_volume PRIVATE hdf5.cpp)
target_link_libraries(sortlast_volume PRIVATE HDF5::HDF5 $<$<BOOL:${HDF5_IS_PARALLEL}>:MPI::MPI_C>)
target_compile_definitions(sortlast_volume PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
