#include "sortlast/comm/agreement.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

namespace sortlast {
namespace {

constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
constexpr std::size_t kMostFields = 16;

// "rank 3", "ranks 0 and 2", "ranks 0-4, 6 and 9": ascending `ranks`, runs of three or more
// written as ranges.
std::string rank_list(const std::vector<int>& ranks) {
  std::vector<std::string> items;
  for (std::size_t i = 0; i < ranks.size();) {
    std::size_t j = i;
    while (j + 1 < ranks.size() && ranks[j + 1] == ranks[j] + 1) ++j;
    if (j - i >= 2) {
      items.push_back(std::to_string(ranks[i]) + "-" + std::to_string(ranks[j]));
    } else {
      for (std::size_t k = i; k <= j; ++k) items.push_back(std::to_string(ranks[k]));
    }
    i = j + 1;
  }
  std::string out = ranks.size() == 1 ? "rank " : "ranks ";
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += i + 1 == items.size() ? " and " : ", ";
    out += items[i];
  }
  return out;
}

// What the ranks told each other on the error path: per rank, its reason's hash (0: none) and,
// for each differing field, whether it knows the value and the value.
struct Census {
  int ranks = 0;
  std::size_t width = 0;
  std::vector<std::int64_t> cells;
  std::int64_t at(int rank, std::size_t column) const {
    return cells[static_cast<std::size_t>(rank) * width + column];
  }
};

std::string refused_part(const Census& census, Communicator& comm, int first, std::string_view error) {
  std::vector<int> refusing;
  bool same_reason = true;
  for (int r = 0; r < census.ranks; ++r) {
    if (census.at(r, 0) == 0) continue;
    refusing.push_back(r);
    same_reason = same_reason && census.at(r, 0) == census.at(first, 0);
  }
  Bytes reason;
  if (comm.rank() == first) {
    const auto* bytes = reinterpret_cast<const std::byte*>(error.data());
    reason.assign(bytes, bytes + error.size());
  }
  comm.broadcast(reason, first);
  const std::string text(reinterpret_cast<const char*>(reason.data()), reason.size());
  if (same_reason && static_cast<int>(refusing.size()) == census.ranks) return text;
  if (same_reason) return rank_list(refusing) + ": " + text;
  return "the input of " + rank_list(refusing) + " is refused; rank " + std::to_string(first) + ": " + text;
}

std::string field_part(const AgreedField& field, const Census& census, std::size_t column) {
  std::map<std::int64_t, std::vector<int>> by_value;
  std::vector<std::int64_t> values_in_rank_order;
  for (int r = 0; r < census.ranks; ++r) {
    if (census.at(r, column) == 0) continue;
    const std::int64_t v = census.at(r, column + 1);
    auto [it, fresh] = by_value.try_emplace(v);
    if (fresh) values_in_rank_order.push_back(v);
    it->second.push_back(r);
  }
  std::string out = "ranks disagree on " + std::string(field.name) + ": ";
  if (field.hashed) {
    std::vector<int> others;
    for (std::size_t k = 1; k < values_in_rank_order.size(); ++k)
      for (int r : by_value[values_in_rank_order[k]]) others.push_back(r);
    std::sort(others.begin(), others.end());
    const std::vector<int>& first = by_value[values_in_rank_order.front()];
    return out + rank_list(others) + (others.size() == 1 ? " differs" : " differ") + " from " + rank_list(first);
  }
  for (std::size_t k = 0; k < values_in_rank_order.size(); ++k) {
    const std::int64_t v = values_in_rank_order[k];
    if (k > 0) out += ", ";
    out += (field.describe ? field.describe(v) : std::to_string(v)) + " on " + rank_list(by_value[v]);
  }
  return out;
}

}  // namespace

std::int64_t agreement_hash(std::string_view bytes, std::int64_t seed) {
  std::uint64_t h = 14695981039346656037ull ^ static_cast<std::uint64_t>(seed);
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return static_cast<std::int64_t>(h & static_cast<std::uint64_t>(kNone));
}

std::string disagreement(Communicator& comm, std::span<const AgreedField> fields, std::string_view error) {
  if (fields.size() > kMostFields) throw std::logic_error("disagreement: more fields than the check has room for");
  // Per field the minimum of the value and of its complement (whose minimum is the complement
  // of the maximum); kNone in both for a rank that does not know it. Last, the first refusing rank.
  std::array<std::int64_t, 2 * kMostFields + 1> cells;
  const std::size_t n = 2 * fields.size();
  for (std::size_t i = 0; i < fields.size(); ++i) {
    cells[2 * i] = fields[i].value ? *fields[i].value : kNone;
    cells[2 * i + 1] = fields[i].value ? ~*fields[i].value : kNone;
  }
  cells[n] = error.empty() ? kNone : comm.rank();
  comm.reduce_all(std::span(cells.data(), n + 1), Communicator::Reduction::min);

  std::vector<std::size_t> differing;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const bool known = cells[2 * i] != kNone || cells[2 * i + 1] != kNone;
    if (known && cells[2 * i] != ~cells[2 * i + 1]) differing.push_back(i);
  }
  const std::int64_t first = cells[n];
  if (first == kNone && differing.empty()) return {};

  // Every rank's row of the census, by a sum to which each rank adds only its own row.
  Census census;
  census.ranks = comm.size();
  census.width = 1 + 2 * differing.size();
  census.cells.assign(static_cast<std::size_t>(census.ranks) * census.width, 0);
  std::int64_t* mine = census.cells.data() + static_cast<std::size_t>(comm.rank()) * census.width;
  mine[0] = error.empty() ? 0 : agreement_hash(error) | 1;
  for (std::size_t k = 0; k < differing.size(); ++k) {
    const AgreedField& f = fields[differing[k]];
    mine[1 + 2 * k] = f.value ? 1 : 0;
    mine[2 + 2 * k] = f.value.value_or(0);
  }
  comm.reduce_all(census.cells, Communicator::Reduction::sum);

  std::string message;
  if (first != kNone) message = refused_part(census, comm, static_cast<int>(first), error);
  for (std::size_t k = 0; k < differing.size(); ++k) {
    if (!message.empty()) message += "; ";
    message += field_part(fields[differing[k]], census, 1 + 2 * k);
  }
  return message;
}

}  // namespace sortlast
