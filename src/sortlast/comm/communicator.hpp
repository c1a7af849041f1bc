// The one seam between sortlast and the message-passing layer. Compositing, partitioning and the
// apps talk to other ranks only through this interface; MpiCommunicator implements it over MPI
// and tests or a simulator may implement it in memory.
//
// Buffers are plain bytes. A call that receives resizes the caller's vector to the message length,
// so repeated stages reuse its capacity.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace sortlast {

using Bytes = std::vector<std::byte>;

// One message of an exchange: `data` goes to rank `peer`.
struct Outgoing {
  int peer;
  std::span<const std::byte> data;
};

// Bytes laid out in memory as `count` blocks of `block_bytes`, block i starting `stride_bytes`
// after block i - 1 (the rows of a rectangle of an image, or every stride-th pixel).
struct StridedBytes {
  std::size_t block_bytes = 0;
  std::size_t stride_bytes = 0;
  std::size_t count = 0;
  std::size_t bytes() const { return block_bytes * count; }
};

class Communicator {
 public:
  virtual ~Communicator() = default;

  virtual int rank() const = 0;
  virtual int size() const = 0;

  // Sends every outgoing message and receives exactly one message from each rank in `sources`,
  // into `received[i]` for sources[i]. Messages are matched by `tag`. Returns when all sends and
  // receives have completed. received.size() must equal sources.size().
  virtual void exchange(std::span<const Outgoing> outgoing, std::span<const int> sources,
                        std::span<Bytes> received, int tag) = 0;

  // Blocking point-to-point send and receive of one message of any length.
  virtual void send(int peer, std::span<const std::byte> data, int tag) = 0;
  virtual void receive(int peer, Bytes& into, int tag) = 0;

  // Root receives every rank's `mine` (its own included) into all[r]; other ranks get `all` empty.
  virtual void gather(std::span<const std::byte> mine, std::vector<Bytes>& all, int root) = 0;

  // Root's `data` is copied to every rank.
  virtual void broadcast(Bytes& data, int root) = 0;
  // As broadcast(), for ranks that may wait long for root (a loop driven by a person): the
  // others test for root's message every `poll`, sleeping in between instead of spinning a core,
  // and call `idle()` after each test that found nothing. The default is broadcast().
  virtual void broadcast_waiting(Bytes& data, int root, std::chrono::microseconds poll,
                                 const std::function<void()>& idle);

  virtual double max(double value) = 0;
  virtual std::int64_t max(std::int64_t value) = 0;
  virtual std::int64_t min(std::int64_t value) = 0;
  // Reductions for whole-volume facts (the value range, voxel counts): every rank gets the
  // minimum or the sum of all ranks' `value`.
  virtual double min(double value) = 0;
  virtual std::int64_t sum(std::int64_t value) = 0;
  // Every rank's `values` combined element by element, in place: all ranks pass as many. One
  // reduction for the lot (the default makes one per element, for communicators that lack it).
  enum class Reduction { min, sum };
  virtual void reduce_all(std::span<std::int64_t> values, Reduction op);
  virtual void barrier() = 0;

  // The ranks of this communicator that pass `member` true, as a communicator of their own
  // (ranks in this one's order); nullptr on the others. Collective over this communicator.
  // Throws std::logic_error where the transport cannot split.
  virtual std::unique_ptr<Communicator> split(bool member);

  // Ends the whole job at once with `code`, from any rank, after printing `message` to stderr.
  [[noreturn]] virtual void abort(const std::string& message, int code) = 0;

  // --- Non-blocking point-to-point, for overlapping communication with compositing ---------
  // A posted operation is named by a handle until a wait reports it complete; the wait then
  // sets the caller's handle to kNoRequest. Messages of any length travel in the same pieces as
  // send() and receive(). Waiting on any handle also moves every other posted operation on.
  // Handles are reused, so that a steady stream of operations allocates nothing.
  using RequestHandle = int;
  static constexpr RequestHandle kNoRequest = -1;
  static constexpr std::size_t kNoneCompleted = static_cast<std::size_t>(-1);

  struct Completion {
    std::size_t index = kNoneCompleted;  // position in the waited-on handles
    std::size_t bytes = 0;               // the length received (0 for a send)
  };

  // Makes room for `count` operations in flight at once, so that posting up to that many (the
  // waits release them) allocates nothing.
  virtual void reserve_requests(std::size_t count) = 0;
  // Starts sending `data`, which must stay unchanged until the send completes, to `peer`.
  virtual RequestHandle post_send(int peer, std::span<const std::byte> data, int tag) = 0;
  // Starts receiving one message of at most buffer.size() bytes from `peer` into `buffer`. A
  // longer message is an error of the sender (MPI ends the job rather than truncate).
  virtual RequestHandle post_receive(int peer, std::span<std::byte> buffer, int tag) = 0;
  // As post_send and post_receive for a message laid out as `layout` from `first` on, moved in
  // place (the sender packs nothing, the receiver unpacks nothing). A strided send must be
  // received by a strided receive of the same total length; the receive completes with the
  // bytes that arrived, fewer than layout.bytes() when the sender sent fewer.
  virtual RequestHandle post_send_strided(int peer, const std::byte* first, const StridedBytes& layout, int tag) = 0;
  virtual RequestHandle post_receive_strided(int peer, std::byte* first, const StridedBytes& layout, int tag) = 0;
  // Blocks until one of `requests` (entries kNoRequest are skipped) completes; returns which, and
  // sets that entry to kNoRequest. Returns index kNoneCompleted when no entry is pending.
  virtual Completion wait_any(std::span<RequestHandle> requests) = 0;
  // As wait_any, without blocking: index kNoneCompleted when none of `requests` has completed yet.
  virtual Completion test_any(std::span<RequestHandle> requests) = 0;
  // Blocks until every entry of `requests` has completed; sets them all to kNoRequest.
  virtual void wait_all(std::span<RequestHandle> requests) = 0;
};

// Used by every rank after a step that may fail on some ranks only: if any rank passes a
// non-empty `error`, the lowest such rank prints "sortlast: error: <error>" and every rank gets
// true back (so all of them can exit non-zero together); otherwise false.
bool any_rank_failed(Communicator& comm, const std::string& error);

// Runs `step` and turns an exception into its message; returns "" on success. Used before
// any_rank_failed(), so that a failure on some ranks becomes one agreed exit on all of them.
template <class F>
std::string attempt(F&& step) {
  try {
    step();
    return {};
  } catch (const std::exception& e) {
    return e.what();
  }
}

}  // namespace sortlast
