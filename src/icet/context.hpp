// An IceT context as this library keeps it: the client's communicator (the context's own
// duplicate), the MPI communicator sortlast composites on (made from it, same ranks in the same
// order), the state, and what the frames keep from one to the next (compositing.hpp).
#pragma once

#include <IceT.h>
#include <mpi.h>

#include <cstdint>
#include <memory>
#include <string>

#include "icet/state.hpp"

namespace sortlast::icet {
class Compositing;
}

struct IceTContextStruct {
  static constexpr std::uint32_t kMagic = 0x51CE7C0Du;
  std::uint32_t magic = kMagic;
  IceTCommunicator communicator = nullptr;  // the context's duplicate of the client's
  // The same processes as an MPI communicator for sortlast's compositor (MPI_COMM_NULL when it
  // could not be made: every frame then fails with `mpi_problem`).
  MPI_Comm mpi = MPI_COMM_NULL;
  std::string mpi_problem;
  sortlast::icet::State state;
  std::unique_ptr<sortlast::icet::Compositing> compositing;

  IceTContextStruct();
  ~IceTContextStruct();
};

namespace sortlast::icet {

// The current context (null before the first icetCreateContext).
IceTContext current();

// The current context's state. A call with no current context has no state to work on: it
// prints one line naming `function` and returns null.
State* current_state(const char* function);

// This process's rank and size in the current context's communicator (0 and 1 without one).
int current_rank();
int current_size();

// Raises an IceT diagnostic of `level` (ICET_DIAG_ERRORS or ICET_DIAG_WARNINGS) with a message
// naming `function` ("icetDrawFrame: ..."): printed as IceT prints it and kept for icetGetError.
void raise(IceTEnum type, IceTBitField level, const char* function, const std::string& message);
inline void error(IceTEnum type, const char* function, const std::string& message) {
  raise(type, ICET_DIAG_ERRORS, function, message);
}
inline void warning(IceTEnum type, const char* function, const std::string& message) {
  raise(type, ICET_DIAG_WARNINGS, function, message);
}
// The diagnostic for a call or argument this library does not implement (docs/icet.md, "What is
// implemented"): an ICET_INVALID_OPERATION error saying so.
void not_implemented(const char* function, const std::string& what);

// "0x%X" of an enum, for messages.
std::string hex(IceTEnum value);

}  // namespace sortlast::icet
