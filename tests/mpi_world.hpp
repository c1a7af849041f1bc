// This process's rank and the number of ranks in MPI_COMM_WORLD, for the MPI tests.
#pragma once

#include <mpi.h>

namespace sortlast::test {

inline int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

inline int world_size() {
  int p = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  return p;
}

}  // namespace sortlast::test
