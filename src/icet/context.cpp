// Contexts: icetCreateContext, icetDestroyContext, icetGetContext, icetSetContext, icetCopyState,
// and the state a new context starts with (IceT's defaults, value for value).
//
// sortlast composites on an MPI communicator, and an IceT client hands over an IceT communicator,
// which may be IceT's MPI one (icetCreateMPICommunicator) or one of the client's own that forwards
// to it (bench/icet_peer.cpp counts messages that way). So a new context learns every process's
// rank in MPI_COMM_WORLD through the client's communicator and makes an MPI communicator of those
// processes, in the same order, with MPI_Comm_create_group (collective over them alone). The
// client's communicator is then used only for the small agreements that open a frame.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "icet/compositing.hpp"
#include "icet/context.hpp"
#include "icet/tiles.hpp"
#include "icet/timing.hpp"

IceTContextStruct::IceTContextStruct() = default;
IceTContextStruct::~IceTContextStruct() = default;

namespace sortlast::icet {
namespace {

IceTContext the_current = nullptr;

bool usable(IceTContext context) { return context != nullptr && context->magic == IceTContextStruct::kMagic; }

// The MPI communicator of the processes of `comm`, in its rank order, or MPI_COMM_NULL with the
// reason in `problem`. Collective over `comm`.
MPI_Comm mpi_of(IceTCommunicator comm, std::string& problem) {
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  const int size = comm->Comm_size(comm);
  // Every process takes part in the gather, so that none is left waiting when one cannot use MPI.
  IceTInt mine = -1;
  if (initialized && !finalized) {
    int world_rank = -1;
    MPI_Comm_rank(MPI_COMM_WORLD, &world_rank);
    mine = world_rank;
  }
  std::vector<IceTInt> world(static_cast<std::size_t>(std::max(size, 1)), -1);
  comm->Allgather(comm, &mine, 1, ICET_INT, world.data());
  if (std::find(world.begin(), world.end(), -1) != world.end()) {
    problem = "MPI is not initialised on every process of the IceT communicator";
    return MPI_COMM_NULL;
  }
  std::vector<IceTInt> sorted = world;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
    problem = "two processes of the IceT communicator are one process of MPI_COMM_WORLD";
    return MPI_COMM_NULL;
  }
  MPI_Group world_group = MPI_GROUP_NULL, group = MPI_GROUP_NULL;
  MPI_Comm_group(MPI_COMM_WORLD, &world_group);
  MPI_Group_incl(world_group, size, world.data(), &group);
  MPI_Comm made = MPI_COMM_NULL;
  constexpr int kTag = 0x51CE;
  const int rc = MPI_Comm_create_group(MPI_COMM_WORLD, group, kTag, &made);
  MPI_Group_free(&group);
  MPI_Group_free(&world_group);
  if (rc != MPI_SUCCESS || made == MPI_COMM_NULL) {
    problem = "MPI_Comm_create_group failed for the processes of the IceT communicator";
    return MPI_COMM_NULL;
  }
  return made;
}

void set_defaults(State& s, int rank, int size) {
  s.set_integer(ICET_DIAGNOSTIC_LEVEL, static_cast<IceTInt>(ICET_DIAG_ALL_NODES | ICET_DIAG_WARNINGS));
  s.set_integer(ICET_RANK, rank);
  s.set_integer(ICET_NUM_PROCESSES, size);
  const IceTFloat black[4] = {0, 0, 0, 0};
  s.set_floats(ICET_BACKGROUND_COLOR, black);
  s.set_integer(ICET_BACKGROUND_COLOR_WORD, 0);
  s.set_integer(ICET_COLOR_FORMAT, static_cast<IceTInt>(ICET_IMAGE_COLOR_RGBA_UBYTE));
  s.set_integer(ICET_DEPTH_FORMAT, static_cast<IceTInt>(ICET_IMAGE_DEPTH_FLOAT));
  reset_tiles(s);
  s.set_doubles(ICET_GEOMETRY_BOUNDS, {});
  s.set_integer(ICET_NUM_BOUNDING_VERTS, 0);
  s.set_integer(ICET_STRATEGY, static_cast<IceTInt>(kStrategyUndefined));
  s.set_integer(ICET_SINGLE_IMAGE_STRATEGY, static_cast<IceTInt>(ICET_SINGLE_IMAGE_STRATEGY_AUTOMATIC));
  s.set_boolean(ICET_STRATEGY_SUPPORTS_ORDERING, false);
  s.set_integer(ICET_COMPOSITE_MODE, static_cast<IceTInt>(ICET_COMPOSITE_MODE_Z_BUFFER));
  std::vector<IceTInt> identity(static_cast<std::size_t>(size));
  for (int r = 0; r < size; ++r) identity[static_cast<std::size_t>(r)] = r;
  s.set_integers(ICET_COMPOSITE_ORDER, identity);
  s.set_integers(ICET_PROCESS_ORDERS, identity);
  s.set_integer(ICET_DATA_REPLICATION_GROUP, rank);
  s.set_integer(ICET_DATA_REPLICATION_GROUP_SIZE, 1);
  s.set_integer(ICET_FRAME_COUNT, 0);
  s.set_integer(ICET_MAGIC_K, ICET_MAGIC_K_DEFAULT);
  s.set_integer(ICET_MAX_IMAGE_SPLIT, ICET_MAX_IMAGE_SPLIT_DEFAULT);
  s.set_pointer(ICET_DRAW_FUNCTION, nullptr);
  s.set_pointer(ICET_RENDER_LAYER_DESTRUCTOR, nullptr);
  s.set_boolean(ICET_FLOATING_VIEWPORT, true);
  s.set_boolean(ICET_ORDERED_COMPOSITE, false);
  s.set_boolean(ICET_CORRECT_COLORED_BACKGROUND, false);
  s.set_boolean(ICET_COMPOSITE_ONE_BUFFER, true);
  s.set_boolean(ICET_INTERLACE_IMAGES, true);
  s.set_boolean(ICET_COLLECT_IMAGES, true);
  s.set_boolean(ICET_RENDER_EMPTY_IMAGES, false);
  s.set_boolean(ICET_IS_DRAWING_FRAME, false);
  s.set_boolean(ICET_PRE_RENDERED, false);
  s.set_integer(ICET_VALID_PIXELS_TILE, -1);
  s.set_integer(ICET_VALID_PIXELS_OFFSET, 0);
  s.set_integer(ICET_VALID_PIXELS_NUM, 0);
  reset_timing(s);
}

// Calls the function a render layer (IceT's GL layer) left in `pname`, if any.
void call_destructor(State& s, IceTEnum pname) {
  if (const void* p = s.pointer(pname)) reinterpret_cast<void (*)(void)>(const_cast<void*>(p))();
}

}  // namespace

IceTContext current() { return the_current; }

State* current_state(const char* function) {
  if (usable(the_current)) return &the_current->state;
  std::printf("ICET:ERROR: sortlast: %s: called with no current IceT context\n", function);
  std::fflush(stdout);
  return nullptr;
}

int current_rank() { return usable(the_current) ? the_current->state.integer(ICET_RANK) : 0; }
int current_size() { return usable(the_current) ? the_current->state.integer(ICET_NUM_PROCESSES) : 1; }

}  // namespace sortlast::icet

using namespace sortlast::icet;

extern "C" {

IceTContext icetCreateContext(IceTCommunicator comm) {
  if (comm == ICET_COMM_NULL || comm->Duplicate == nullptr) {
    std::printf("ICET:ERROR: sortlast: icetCreateContext: the communicator is null\n");
    std::fflush(stdout);
    return nullptr;
  }
  auto* context = new IceTContextStruct;
  context->communicator = comm->Duplicate(comm);
  the_current = context;
  IceTCommunicator c = context->communicator;
  set_defaults(context->state, c->Comm_rank(c), c->Comm_size(c));
  context->mpi = mpi_of(c, context->mpi_problem);
  context->compositing = std::make_unique<Compositing>();
  if (context->mpi == MPI_COMM_NULL)
    error(ICET_INVALID_OPERATION, "icetCreateContext", context->mpi_problem + ": frames cannot be composited");
  return context;
}

void icetDestroyContext(IceTContext context) {
  if (!usable(context)) {
    error(ICET_INVALID_VALUE, "icetDestroyContext", "not a context");
    return;
  }
  IceTContext saved = the_current == context ? nullptr : the_current;
  the_current = context;
  call_destructor(context->state, ICET_RENDER_LAYER_DESTRUCTOR);
  context->compositing.reset();
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (context->mpi != MPI_COMM_NULL && !finalized) MPI_Comm_free(&context->mpi);
  context->communicator->Destroy(context->communicator);
  context->magic = 0;
  delete context;
  the_current = saved;
}

IceTContext icetGetContext(void) { return the_current; }

void icetSetContext(IceTContext context) {
  if (context != nullptr && !usable(context)) {
    error(ICET_INVALID_VALUE, "icetSetContext", "invalid context");
    return;
  }
  the_current = context;
}

void icetCopyState(IceTContext dest, const IceTContext src) {
  if (!usable(dest) || !usable(src)) {
    error(ICET_INVALID_VALUE, "icetCopyState", "invalid context");
    return;
  }
  // Every value, as IceT copies it (rank and size included: both contexts are on the same
  // processes).
  dest->state.copy_from(src->state);
}

}  // extern "C"
