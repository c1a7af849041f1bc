#include "sortlast/composite/fault_injection.hpp"

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

namespace sortlast {
namespace {

enum class FaultMode { none, exit, raise };

struct FaultSpec {
  FaultMode mode = FaultMode::none;
  int rank = -1;
  int stage = -1;
  std::string error;  // why the variable was refused; empty when it was understood
};

// A non-negative decimal number filling all of `text`, or -1.
int parse_count(std::string_view text) {
  int value = -1;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc{} && end == text.data() + text.size() && value >= 0 ? value : -1;
}

// Parses RANK:STAGE[:exit|throw]; anything else is refused rather than silently ignored.
FaultSpec parse_fault(const char* variable) {
  FaultSpec spec;
  if (variable == nullptr || *variable == '\0') return spec;
  const std::string_view text(variable);
  const std::size_t first = text.find(':');
  const std::size_t second = first == std::string_view::npos ? first : text.find(':', first + 1);
  spec.rank = parse_count(text.substr(0, first));
  spec.stage = first == std::string_view::npos ? -1 : parse_count(text.substr(first + 1, second - first - 1));
  const std::string_view mode = second == std::string_view::npos ? "exit" : text.substr(second + 1);
  if (spec.rank < 0 || spec.stage < 1 || (mode != "exit" && mode != "throw")) {
    spec.error = "SORTLAST_FAULT='" + std::string(text) +
                 "' is not RANK:STAGE[:exit|throw] (RANK >= 0, STAGE >= 1, e.g. 1:2:throw)";
    return spec;
  }
  spec.mode = mode == "throw" ? FaultMode::raise : FaultMode::exit;
  return spec;
}

}  // namespace

void inject_fault_if_asked(int rank, int stage) {
  static const FaultSpec spec = parse_fault(std::getenv("SORTLAST_FAULT"));
  if (!spec.error.empty()) throw std::invalid_argument(spec.error);
  if (spec.mode == FaultMode::none || rank != spec.rank || stage != spec.stage) return;
  const std::string what = "fault injected on rank " + std::to_string(rank) + " at stage " + std::to_string(stage);
  if (spec.mode == FaultMode::raise) throw std::runtime_error(what);
  std::fprintf(stderr, "sortlast: error: %s (exiting)\n", what.c_str());
  std::fflush(stderr);
  std::_Exit(3);
}

}  // namespace sortlast
