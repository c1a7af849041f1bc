// The check that opens every collective call of the public APIs: the ranks learn, in one small
// reduction, whether they agree on what must match (sizes, format, method, root, order) and
// whether every rank's own input is usable, so that a bad call fails with the same message on
// every rank instead of hanging or going wrong on some of them. Nothing else is sent before it.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "sortlast/comm/communicator.hpp"

namespace sortlast {

// One fact every rank of a call must share, as a 64-bit value (text travels as its hash).
struct AgreedField {
  std::string_view name;               // for the message: "the image width"
  std::optional<std::int64_t> value;   // empty: this rank does not know it (it refuses the call)
  // How a value reads in the message; null: as a number; hashed: the message names only the ranks.
  std::string (*describe)(std::int64_t) = nullptr;
  bool hashed = false;
};

// Collective over `comm`: every rank passes the same fields, with its own values, and `error`, why
// its own input is unusable ("" if it is fine). Returns "" on every rank when the known values of
// each field are equal and no rank has an error; otherwise the same one line on every rank, naming
// the refusing ranks (with the first one's reason) and each differing field with the ranks on each
// side. One reduction of 2 x fields + 1 values; on the error path, a second one of a row per rank
// and a broadcast of the first refusing rank's reason.
std::string disagreement(Communicator& comm, std::span<const AgreedField> fields, std::string_view error);

// A 64-bit hash of `bytes` (FNV-1a), non-negative, for text fields such as a method name.
std::int64_t agreement_hash(std::string_view bytes, std::int64_t seed = 0);

}  // namespace sortlast
