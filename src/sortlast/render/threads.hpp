// How many threads one rank casts rays with when --threads is not given.
#pragma once

namespace sortlast {

// The number of cores this process may run on (its affinity mask), at least 1.
int available_cores();

// The number of ranks of this job on this node, as the MPI launcher says in the environment
// (Open MPI's OMPI_COMM_WORLD_LOCAL_SIZE, MPICH's MPI_LOCALNRANKS); 1 when neither is set or
// either is malformed.
int ranks_on_this_node();

// The default thread count of a rank: when its affinity mask is all the node's online cores
// (the launcher did not bind it), those cores divided among the `ranks_on_node` ranks that share
// them; when the launcher bound it to fewer, all of its mask. At least 1.
int default_render_threads(int ranks_on_node);

}  // namespace sortlast
