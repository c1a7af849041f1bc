// Communicator over MPI_COMM_WORLD (or a duplicate of another communicator).
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>

#include "sortlast/comm/communicator.hpp"

namespace sortlast {

// Owns MPI initialisation for the life of the program: construct once in main().
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

// Finalizes MPI now (if it is not yet), but ends the process with `code`, stdout and stderr
// flushed, when that takes longer than `grace`. For a job its launcher is tearing down: Open MPI
// 4's mpirun, given SIGINT or SIGTERM, sends the ranks SIGTERM and SIGKILL a second later, and
// MPI_Finalize meanwhile waits about two seconds for it.
void finalize_mpi_within(std::chrono::milliseconds grace, int code);

// MPI counts are int, so a message travels as pieces of at most this many bytes (1 GiB): full
// pieces, then one shorter piece, possibly empty, that ends it. Every rank must use the same size.
inline constexpr std::size_t kDefaultMessageChunk = std::size_t{1} << 30;

// `chunk_bytes` itself when it is in [1, INT_MAX]; throws std::invalid_argument otherwise.
std::size_t checked_message_chunk(std::size_t chunk_bytes);

// A communicator over a private duplicate of MPI_COMM_WORLD. Messages of any length (up to
// memory) are sent in pieces of `chunk_bytes`; tests pass a small chunk to exercise splitting.
std::unique_ptr<Communicator> make_world_communicator(std::size_t chunk_bytes = kDefaultMessageChunk);

}  // namespace sortlast
