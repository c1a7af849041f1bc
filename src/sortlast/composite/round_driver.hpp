// The rounds of one rank's plan over a Communicator: each round's messages overlapped with the
// pixel work (receives posted at once, sends encoded and posted one by one, each received
// message combined as soon as it and those before it in plan order have arrived).
#pragma once

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/fault_injection.hpp"
#include "sortlast/composite/rank_compositor.hpp"

namespace sortlast {

// Owns the receive slots, send messages and request handles of the rounds, sized once per plan
// (they only grow), so that running the rounds of a sized plan allocates nothing.
template <class P, class W>
class RoundDriver {
 public:
  static constexpr int kRoundTagBase = 1000;

  // Sizes every buffer for the rounds of `rank` (its plan as it runs them, in its buffer), and
  // makes room in `comm` for `also_in_flight` more requests than the rounds need (the gather's).
  void size_for(const RankCompositor<P, W>& rank, Communicator& comm, std::size_t also_in_flight) {
    const Plan& plan = rank.plan();
    encoding_ = rank.encoding();
    width_ = rank.buffer_width();
    std::size_t most_receives = 0, most_sends = 0, most_in_flight = also_in_flight;
    for (const Round& r : plan.rounds) {
      most_receives = std::max(most_receives, r.receives.size());
      most_sends = std::max(most_sends, r.sends.size());
      most_in_flight = std::max(most_in_flight, r.receives.size() + r.sends.size());
    }
    if (receive_slots_.size() < most_receives) receive_slots_.resize(most_receives);
    if (send_messages_.size() < most_sends) send_messages_.resize(most_sends);
    for (const Round& r : plan.rounds) {
      for (std::size_t i = 0; i < r.receives.size(); ++i) {
        const std::size_t need = max_message_bytes(encoding_, r.receives[i].region, width_, sizeof(W));
        if (receive_slots_[i].size() < need) receive_slots_[i].resize(need);
      }
      for (std::size_t i = 0; i < r.sends.size(); ++i)
        send_messages_[i].reserve(max_message_bytes(encoding_, r.sends[i].region, width_, sizeof(W)));
    }
    comm.reserve_requests(most_in_flight);
    receive_handles_.assign(std::max(receive_handles_.size(), most_receives), Communicator::kNoRequest);
    send_handles_.assign(std::max(send_handles_.size(), most_sends), Communicator::kNoRequest);
    arrived_.assign(std::max(arrived_.size(), most_receives), 0);
    lengths_.assign(std::max(lengths_.size(), most_receives), 0);
  }

  // Runs every round of `rank` (whose plan this driver was sized for) over `comm`. Throws
  // WireError for a malformed message, std::logic_error for an encoder that broke its bound.
  void run(Communicator& comm, RankCompositor<P, W>& rank) {
    for (std::size_t k = 0; k < rank.rounds(); ++k) {
      inject_fault_if_asked(comm.rank(), static_cast<int>(k) + 1);
      const Round& round = rank.round(k);
      const int tag = kRoundTagBase + static_cast<int>(k);
      const std::size_t receives = round.receives.size(), sends = round.sends.size();
      rank.begin_round(k);
      double t_comm = 0;
      Stopwatch clock;
      for (std::size_t i = 0; i < receives; ++i) {
        ReceiveBuffer& slot = receive_slots_[i];
        receive_handles_[i] = comm.post_receive(round.receives[i].peer, std::span(slot.data(), slot.size()), tag);
        arrived_[i] = 0;
      }
      t_comm += clock.lap();
      // Combines in plan order ("over" is not commutative) each message as soon as it and all
      // before it have arrived; later ones wait in their buffers. Returns false when a look
      // without blocking found nothing.
      std::size_t next = 0;
      const auto combine_arrived = [&](bool block) {
        clock.lap();
        const std::span<Communicator::RequestHandle> pending(receive_handles_.data(), receives);
        const Communicator::Completion c = block ? comm.wait_any(pending) : comm.test_any(pending);
        t_comm += clock.lap();
        if (c.index == Communicator::kNoneCompleted) {
          if (block) throw std::logic_error("round lost a receive");
          return false;
        }
        arrived_[c.index] = 1;
        lengths_[c.index] = c.bytes;
        for (; next < receives && arrived_[next]; ++next)
          rank.composite_receive(k, next, std::span<const std::byte>(receive_slots_[next].data(), lengths_[next]));
        return true;
      };
      // Each send is posted as soon as it is encoded; between encodings, what has arrived is
      // combined (several sends: radix-k and direct-send).
      for (std::size_t i = 0; i < sends; ++i) {
        rank.encode_send(k, i, send_messages_[i]);
        check_length(send_messages_[i].size(), max_message_bytes(encoding_, round.sends[i].region, width_, sizeof(W)));
        clock.lap();
        send_handles_[i] = comm.post_send(round.sends[i].peer, send_messages_[i], tag);
        t_comm += clock.lap();
        if (i + 1 < sends)
          while (next < receives && combine_arrived(false)) {
          }
      }
      while (next < receives) combine_arrived(true);
      clock.lap();
      comm.wait_all(std::span(send_handles_.data(), sends));
      t_comm += clock.lap();
      rank.add_comm_time(k, t_comm);
    }
  }

 private:
  // Receive storage that is not written when it grows: the pages are touched first by MPI.
  using ReceiveBuffer = std::vector<std::byte, ZeroedAllocator<std::byte>>;

  static void check_length(std::size_t length, std::size_t bound) {
    if (length > bound)
      throw std::logic_error("an encoded message of " + std::to_string(length) + " bytes exceeds the bound of " +
                             std::to_string(bound) + " bytes that receive buffers are sized for");
  }

  EncodingKind encoding_ = EncodingKind::full;
  std::int64_t width_ = 0;
  std::vector<ReceiveBuffer> receive_slots_;  // receive i of a round lands in slot i
  std::vector<Bytes> send_messages_;          // send i of a round is encoded into message i
  std::vector<Communicator::RequestHandle> receive_handles_, send_handles_;
  std::vector<char> arrived_;
  std::vector<std::size_t> lengths_;
};

}  // namespace sortlast
