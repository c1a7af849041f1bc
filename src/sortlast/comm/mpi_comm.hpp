// A communicator over any MPI communicator of the caller's (MPI_COMM_WORLD, one made by
// MPI_Comm_split, ...). Apart from the public API header, the one header outside comm/'s sources
// that brings <mpi.h> in: include it only where an MPI_Comm is at hand.
#pragma once

#include <mpi.h>

#include <memory>

#include "sortlast/comm/mpi_communicator.hpp"

namespace sortlast {

// A communicator over a private duplicate of `base` (so its messages never meet the caller's),
// freed when it is destroyed. Collective over `base`, which MPI must have been initialised for;
// throws std::invalid_argument for MPI_COMM_NULL and std::runtime_error if MPI fails.
std::unique_ptr<Communicator> make_communicator(MPI_Comm base, std::size_t chunk_bytes = kDefaultMessageChunk);

}  // namespace sortlast
