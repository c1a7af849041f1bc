#include "sortlast/partition/hdf5_read.hpp"

#include <hdf5.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "sortlast/volume/hdf5.hpp"
#ifdef H5_HAVE_PARALLEL
#include "sortlast/comm/mpi_comm.hpp"
#endif

namespace sortlast {

namespace {

#ifdef H5_HAVE_PARALLEL
// A property list of `kind`, closed when the object goes.
class PropertyList {
 public:
  explicit PropertyList(hid_t kind) : id_(H5Pcreate(kind)) {
    if (id_ < 0) throw std::runtime_error("cannot create an HDF5 property list");
  }
  ~PropertyList() { H5Pclose(id_); }
  PropertyList(const PropertyList&) = delete;
  PropertyList& operator=(const PropertyList&) = delete;
  hid_t id() const { return id_; }

 private:
  hid_t id_;
};

// What HDF5 did with a collective transfer, for the statistics.
std::string collective_how(hid_t transfer) {
  H5D_mpio_actual_io_mode_t mode = H5D_MPIO_NO_COLLECTIVE;
  if (H5Pget_mpio_actual_io_mode(transfer, &mode) < 0) mode = H5D_MPIO_NO_COLLECTIVE;
  switch (mode) {
    case H5D_MPIO_CONTIGUOUS_COLLECTIVE: return "collective HDF5 hyperslabs (MPI-IO, contiguous)";
    case H5D_MPIO_CHUNK_COLLECTIVE: return "collective HDF5 hyperslabs (MPI-IO, chunked)";
    case H5D_MPIO_CHUNK_MIXED: return "collective HDF5 hyperslabs (MPI-IO, chunked, partly independent)";
    default: return "HDF5 hyperslabs through MPI-IO (this rank's read was independent)";
  }
}
#endif

}  // namespace

bool hdf5_collective_by_default() {
  const char* independent = std::getenv("SORTLAST_HDF5_INDEPENDENT");
  return !(independent && std::strcmp(independent, "1") == 0);
}

Hdf5BrickRead read_hdf5_brick(Communicator& comm, const VoxelLayout& layout, const Dims3& lo, const Dims3& size,
                              bool collective) {
  // Every rank must take the same path: one reduction settles it.
  const bool together = comm.min(std::int64_t{collective ? 1 : 0}) == 1;
#ifdef H5_HAVE_PARALLEL
  if (const auto mpi = mpi_comm_of(comm); together && mpi) {
    const PropertyList file_access(H5P_FILE_ACCESS), transfer(H5P_DATASET_XFER);
    if (H5Pset_fapl_mpio(file_access.id(), *mpi, MPI_INFO_NULL) < 0 ||
        H5Pset_dxpl_mpio(transfer.id(), H5FD_MPIO_COLLECTIVE) < 0)
      throw std::runtime_error(layout.what + ": cannot set up HDF5's MPI-IO driver");
    VoxelArray voxels = read_hdf5_box(layout, lo, size, {file_access.id(), transfer.id(), true});
    return {std::move(voxels), collective_how(transfer.id())};
  }
#else
  (void)together;
#endif
  return {read_hdf5_box(layout, lo, size), "independent HDF5 hyperslabs"};
}

}  // namespace sortlast
