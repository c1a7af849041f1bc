// IceT's diagnostics: icetRaiseDiagnostic (called by the IceT GL and MPI layers too), icetGetError
// and icetDiagnostics. A diagnostic is printed on standard output as IceT prints it ("ICET,<rank>:
// ERROR: ..." on every rank with ICET_DIAG_ALL_NODES, "ICET:ERROR: ..." on rank 0 alone without)
// when the context's ICET_DIAGNOSTIC_LEVEL includes its level. The messages of this library begin
// with "sortlast: <function>:" so that a user can tell them from IceT's.
#include <cstdarg>
#include <cstdio>
#include <string>

#include "icet/context.hpp"

namespace sortlast::icet {
namespace {

// The error icetGetError returns next, and its level: the first error or warning since the last
// icetGetError, or a later one of a more severe level (IceT keeps one for the whole process).
IceTEnum pending_error = ICET_NO_ERROR;
IceTBitField pending_level = 0;

void print(IceTEnum type, IceTBitField level, const std::string& message) {
  if (pending_error == ICET_NO_ERROR || level < pending_level) {
    pending_error = type;
    pending_level = level;
  }
  State* s = current() ? &current()->state : nullptr;
  if (s == nullptr) {
    std::printf("ICET:%s: %s\n", (level & 0xFF) == ICET_DIAG_ERRORS ? "ERROR" : "WARNING", message.c_str());
    std::fflush(stdout);
    return;
  }
  const auto wanted = static_cast<IceTBitField>(s->integer(ICET_DIAGNOSTIC_LEVEL));
  if ((wanted & level) != level) return;
  const int rank = current_rank();
  std::string prefix;
  if ((wanted & ICET_DIAG_ALL_NODES) != 0) prefix = "ICET," + std::to_string(rank) + ":";
  else if (rank == 0) prefix = "ICET:";
  else return;
  switch (level & 0xFF) {
    case ICET_DIAG_ERRORS: prefix += "ERROR:"; break;
    case ICET_DIAG_WARNINGS: prefix += "WARNING:"; break;
    case ICET_DIAG_DEBUG: prefix += "DEBUG:"; break;
    default: break;
  }
  std::printf("%s %s\n", prefix.c_str(), message.c_str());
  std::fflush(stdout);
}

}  // namespace

void raise(IceTEnum type, IceTBitField level, const char* function, const std::string& message) {
  print(type, level, std::string("sortlast: ") + function + ": " + message);
}

void not_implemented(const char* function, const std::string& what) {
  error(ICET_INVALID_OPERATION, function, what + " is not implemented by sortlast's IceT library (docs/icet.md)");
}

std::string hex(IceTEnum value) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%X", static_cast<unsigned>(value));
  return text;
}

}  // namespace sortlast::icet

using namespace sortlast::icet;

extern "C" {

void icetRaiseDiagnostic(IceTEnum type, IceTBitField level, const char* /*file*/, int /*line*/, const char* format,
                         ...) {
  char message[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(message, sizeof message, format != nullptr ? format : "", args);
  va_end(args);
  print(type, level, message);
}

IceTEnum icetGetError(void) {
  const IceTEnum e = pending_error;
  pending_error = ICET_NO_ERROR;
  pending_level = 0;
  return e;
}

void icetDiagnostics(IceTBitField mask) {
  if (State* s = current_state("icetDiagnostics")) s->set_integer(ICET_DIAGNOSTIC_LEVEL, static_cast<IceTInt>(mask));
}

}  // extern "C"
