// A communicator over any MPI communicator of the caller's (MPI_COMM_WORLD, one made by
// MPI_Comm_split, ...). Apart from the public API header, the one header outside comm/'s sources
// that brings <mpi.h> in: include it only where an MPI_Comm is at hand.
#pragma once

#include <mpi.h>

#include <memory>
#include <optional>

#include "sortlast/comm/mpi_communicator.hpp"

namespace sortlast {

// A communicator over a private duplicate of `base` (so its messages never meet the caller's),
// freed when it is destroyed. Collective over `base`, which MPI must have been initialised for;
// throws std::invalid_argument for MPI_COMM_NULL and std::runtime_error if MPI fails.
std::unique_ptr<Communicator> make_communicator(MPI_Comm base, std::size_t chunk_bytes = kDefaultMessageChunk);

// The MPI communicator under `comm` when `comm` is one of this library's MPI communicators, for a
// collective call outside the seam that must name one (an MPI-IO read of HDF5) and that every
// rank of `comm` makes together; nullopt for any other communicator (an in-memory one of tests).
std::optional<MPI_Comm> mpi_comm_of(const Communicator& comm);

}  // namespace sortlast
