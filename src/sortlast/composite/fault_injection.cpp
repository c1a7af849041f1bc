#include "sortlast/composite/fault_injection.hpp"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace sortlast {

void inject_fault_if_asked(int rank, int stage) {
  static const char* const spec = std::getenv("SORTLAST_FAULT");
  if (spec == nullptr || *spec == '\0') return;
  int fault_rank = -1, fault_stage = -1;
  char mode[16] = "exit";
  if (std::sscanf(spec, "%d:%d:%15s", &fault_rank, &fault_stage, mode) < 2)
    throw std::invalid_argument(std::string("SORTLAST_FAULT='") + spec + "' is not RANK:STAGE[:exit|throw]");
  if (rank != fault_rank || stage != fault_stage) return;
  const std::string what = "fault injected on rank " + std::to_string(rank) + " at stage " + std::to_string(stage);
  if (std::string(mode) == "throw") throw std::runtime_error(what);
  std::fprintf(stderr, "sortlast: error: %s (exiting)\n", what.c_str());
  std::fflush(stderr);
  std::_Exit(3);
}

}  // namespace sortlast
