// Communicator over MPI_COMM_WORLD (or a duplicate of another communicator).
#pragma once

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

// A communicator over a private duplicate of MPI_COMM_WORLD.
std::unique_ptr<Communicator> make_world_communicator();

}  // namespace sortlast
