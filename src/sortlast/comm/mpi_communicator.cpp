#include "sortlast/comm/mpi_communicator.hpp"

#include <mpi.h>

#include "sortlast/comm/mpi_comm.hpp"

#include <algorithm>
#include <climits>
#include <condition_variable>
#include <cstdlib>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace sortlast {

std::size_t checked_message_chunk(std::size_t chunk_bytes) {
  if (chunk_bytes < 1 || chunk_bytes > static_cast<std::size_t>(INT_MAX))
    throw std::invalid_argument("MPI message chunk of " + std::to_string(chunk_bytes) +
                                " bytes is outside [1, " + std::to_string(INT_MAX) + "]");
  return chunk_bytes;
}

namespace {

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI call failed: ") + what);
}

// A length that the caller has made at most the chunk size, hence at most INT_MAX.
int as_int(std::size_t n) { return static_cast<int>(n); }

// Every message travels as bytes / chunk + 1 MPI messages with the same peer and tag: full
// pieces of `chunk_` bytes, then one shorter piece (possibly empty) that ends it. MPI keeps
// messages between one pair of ranks with one tag in order, so the receiver appends pieces until
// a short one arrives. A message shorter than the chunk is one MPI message, as before chunking.
class MpiCommunicator final : public Communicator {
 public:
  explicit MpiCommunicator(std::size_t chunk_bytes) : chunk_(checked_message_chunk(chunk_bytes)) {
    check(MPI_Comm_dup(MPI_COMM_WORLD, &comm_), "MPI_Comm_dup");
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
  }
  // Over a duplicate of the caller's communicator `base`.
  MpiCommunicator(MPI_Comm base, std::size_t chunk_bytes) : chunk_(checked_message_chunk(chunk_bytes)) {
    if (base == MPI_COMM_NULL) throw std::invalid_argument("the MPI communicator is MPI_COMM_NULL");
    check(MPI_Comm_dup(base, &comm_), "MPI_Comm_dup");
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
  }
  // Over `adopted` itself (made by a split), which it frees.
  struct Adopt {};
  MpiCommunicator(Adopt, MPI_Comm adopted, std::size_t chunk_bytes) : chunk_(chunk_bytes), comm_(adopted) {
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
  }
  ~MpiCommunicator() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Comm_free(&comm_);
  }

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  MPI_Comm handle() const { return comm_; }

  void exchange(std::span<const Outgoing> outgoing, std::span<const int> sources,
                std::span<Bytes> received, int tag) override {
    if (received.size() != sources.size()) throw std::logic_error("exchange: one buffer per source");
    requests_.clear();
    for (const Outgoing& o : outgoing) {
      for_each_piece(o.data, [&](const std::byte* p, std::size_t n) {
        requests_.push_back(MPI_REQUEST_NULL);
        check(MPI_Isend(p, as_int(n), MPI_BYTE, o.peer, tag, comm_, &requests_.back()), "MPI_Isend");
      });
    }
    for (std::size_t i = 0; i < sources.size(); ++i) receive(sources[i], received[i], tag);
    check(MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE),
          "MPI_Waitall");
  }

  void send(int peer, std::span<const std::byte> data, int tag) override {
    for_each_piece(data, [&](const std::byte* p, std::size_t n) {
      check(MPI_Send(p, as_int(n), MPI_BYTE, peer, tag, comm_), "MPI_Send");
    });
  }

  void receive(int peer, Bytes& into, int tag) override {
    into.clear();
    for (;;) {
      MPI_Message message;
      MPI_Status status;
      check(MPI_Mprobe(peer, tag, comm_, &message, &status), "MPI_Mprobe");
      int count = 0;
      check(MPI_Get_count(&status, MPI_BYTE, &count), "MPI_Get_count");
      if (count < 0 || static_cast<std::size_t>(count) > chunk_)
        throw std::runtime_error("message piece of " + std::to_string(count) + " bytes from rank " +
                                 std::to_string(peer) + " exceeds the chunk of " + std::to_string(chunk_) +
                                 " bytes: ranks disagree on the chunk size");
      const std::size_t at = into.size();
      into.resize(at + static_cast<std::size_t>(count));
      check(MPI_Mrecv(into.data() + at, count, MPI_BYTE, &message, MPI_STATUS_IGNORE), "MPI_Mrecv");
      if (static_cast<std::size_t>(count) < chunk_) return;
    }
  }

  void gather(std::span<const std::byte> mine, std::vector<Bytes>& all, int root) override {
    // Lengths travel as 64-bit; the pixels through one MPI_Gatherv when every length and their
    // total fit its int counts and the chunk, else as chunked point-to-point messages to the root.
    const auto n = static_cast<long long>(mine.size());
    std::vector<long long> lengths(rank_ == root ? static_cast<std::size_t>(size_) : 0);
    check(MPI_Gather(&n, 1, MPI_LONG_LONG, lengths.data(), 1, MPI_LONG_LONG, root, comm_), "MPI_Gather");
    long long total = 0;
    for (const long long len : lengths) total += len;
    int small = rank_ != root || total <= static_cast<long long>(chunk_) ? 1 : 0;
    check(MPI_Bcast(&small, 1, MPI_INT, root, comm_), "MPI_Bcast");
    all.clear();
    if (!small) {
      constexpr int kGatherTag = 0x5047;  // private: gather() is collective, nothing else uses it
      if (rank_ != root) return send(root, mine, kGatherTag);
      all.resize(static_cast<std::size_t>(size_));
      for (int r = 0; r < size_; ++r) {
        if (r == root) all[static_cast<std::size_t>(r)].assign(mine.begin(), mine.end());
        else receive(r, all[static_cast<std::size_t>(r)], kGatherTag);
      }
      return;
    }
    std::vector<int> counts, offsets;
    Bytes flat;
    if (rank_ == root) {
      counts.resize(static_cast<std::size_t>(size_));
      offsets.resize(static_cast<std::size_t>(size_));
      int at = 0;
      for (std::size_t r = 0; r < counts.size(); ++r) {
        counts[r] = static_cast<int>(lengths[r]);
        offsets[r] = at;
        at += counts[r];
      }
      flat.resize(static_cast<std::size_t>(total));
    }
    check(MPI_Gatherv(mine.data(), as_int(mine.size()), MPI_BYTE, flat.data(), counts.data(), offsets.data(),
                      MPI_BYTE, root, comm_),
          "MPI_Gatherv");
    if (rank_ != root) return;
    all.resize(static_cast<std::size_t>(size_));
    for (std::size_t r = 0; r < all.size(); ++r)
      all[r].assign(flat.begin() + offsets[r], flat.begin() + offsets[r] + counts[r]);
  }

  void broadcast(Bytes& data, int root) override {
    long long n = static_cast<long long>(data.size());
    check(MPI_Bcast(&n, 1, MPI_LONG_LONG, root, comm_), "MPI_Bcast");
    data.resize(static_cast<std::size_t>(n));
    for (std::size_t at = 0; at < data.size(); at += chunk_) {
      const std::size_t piece = std::min(chunk_, data.size() - at);
      check(MPI_Bcast(data.data() + at, as_int(piece), MPI_BYTE, root, comm_), "MPI_Bcast");
    }
  }

  // The length through a non-blocking broadcast that the other ranks test and sleep on (Open
  // MPI's blocking MPI_Bcast spins), then the bytes as broadcast() sends them.
  void broadcast_waiting(Bytes& data, int root, std::chrono::microseconds poll,
                         const std::function<void()>& idle) override {
    long long n = static_cast<long long>(data.size());
    MPI_Request request = MPI_REQUEST_NULL;
    check(MPI_Ibcast(&n, 1, MPI_LONG_LONG, root, comm_, &request), "MPI_Ibcast");
    if (rank_ == root) check(MPI_Wait(&request, MPI_STATUS_IGNORE), "MPI_Wait");
    while (request != MPI_REQUEST_NULL) {
      int done = 0;
      check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test");
      if (done) break;
      if (idle) idle();
      std::this_thread::sleep_for(poll);
    }
    data.resize(static_cast<std::size_t>(n));
    for (std::size_t at = 0; at < data.size(); at += chunk_) {
      const std::size_t piece = std::min(chunk_, data.size() - at);
      check(MPI_Bcast(data.data() + at, as_int(piece), MPI_BYTE, root, comm_), "MPI_Bcast");
    }
  }

  double max(double value) override { return all_reduced(value, MPI_DOUBLE, MPI_MAX); }
  std::int64_t max(std::int64_t value) override { return all_reduced(value, MPI_INT64_T, MPI_MAX); }
  std::int64_t min(std::int64_t value) override { return all_reduced(value, MPI_INT64_T, MPI_MIN); }
  double min(double value) override { return all_reduced(value, MPI_DOUBLE, MPI_MIN); }
  std::int64_t sum(std::int64_t value) override { return all_reduced(value, MPI_INT64_T, MPI_SUM); }
  void reduce_all(std::span<std::int64_t> values, Reduction op) override {
    check(MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_INT64_T,
                        op == Reduction::min ? MPI_MIN : MPI_SUM, comm_),
          "MPI_Allreduce");
  }
  void barrier() override { check(MPI_Barrier(comm_), "MPI_Barrier"); }

  void reserve_requests(std::size_t count) override {
    ops_.reserve(count);
    active_.reserve(count);
    free_ops_.reserve(count);
  }

  RequestHandle post_send(int peer, std::span<const std::byte> data, int tag) override {
    const RequestHandle h = new_operation(false, peer, tag, data.size());
    ops_[static_cast<std::size_t>(h)].send_data = data.data();
    post_piece(h);
    return h;
  }

  RequestHandle post_receive(int peer, std::span<std::byte> buffer, int tag) override {
    const RequestHandle h = new_operation(true, peer, tag, buffer.size());
    ops_[static_cast<std::size_t>(h)].receive_data = buffer.data();
    post_piece(h);
    return h;
  }

  RequestHandle post_send_strided(int peer, const std::byte* first, const StridedBytes& layout, int tag) override {
    const RequestHandle h = new_operation(false, peer, tag, layout.bytes());
    Operation& op = ops_[static_cast<std::size_t>(h)];
    op.send_data = first;
    op.strided = true;
    op.layout = layout;
    post_piece(h);
    return h;
  }

  RequestHandle post_receive_strided(int peer, std::byte* first, const StridedBytes& layout, int tag) override {
    const RequestHandle h = new_operation(true, peer, tag, layout.bytes());
    Operation& op = ops_[static_cast<std::size_t>(h)];
    op.receive_data = first;
    op.strided = true;
    op.layout = layout;
    post_piece(h);
    return h;
  }

  Completion wait_any(std::span<RequestHandle> requests) override { return complete_any(requests, true); }
  Completion test_any(std::span<RequestHandle> requests) override { return complete_any(requests, false); }

  // The first completed entry of `requests`, moving the pieces in flight on meanwhile: until one
  // completes when `block`, else with one look at what has finished.
  Completion complete_any(std::span<RequestHandle> requests, bool block) {
    for (bool looked = false;; looked = true) {
      bool pending = false;
      for (std::size_t i = 0; i < requests.size(); ++i) {
        const RequestHandle h = requests[i];
        if (h == kNoRequest) continue;
        if (h < 0 || static_cast<std::size_t>(h) >= ops_.size() || !ops_[static_cast<std::size_t>(h)].in_use)
          throw std::logic_error("wait on a request handle that is not posted");
        pending = true;
        Operation& op = ops_[static_cast<std::size_t>(h)];
        if (!op.complete) continue;
        const Completion done{i, op.receive ? op.done : 0};
        op.in_use = false;
        free_ops_.push_back(h);
        requests[i] = kNoRequest;
        return done;
      }
      if (!pending || (!block && looked)) return {};
      if (block) {
        progress();
      } else {
        while (progress_if_done()) {
        }
      }
    }
  }

  void wait_all(std::span<RequestHandle> requests) override {
    while (wait_any(requests).index != kNoneCompleted) {
    }
  }

  std::unique_ptr<Communicator> split(bool member) override {
    MPI_Comm part = MPI_COMM_NULL;
    check(MPI_Comm_split(comm_, member ? 0 : MPI_UNDEFINED, rank_, &part), "MPI_Comm_split");
    if (part == MPI_COMM_NULL) return nullptr;
    return std::make_unique<MpiCommunicator>(Adopt{}, part, chunk_);
  }

  [[noreturn]] void abort(const std::string& message, int code) override {
    std::fprintf(stderr, "sortlast: error: %s\n", message.c_str());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::abort();
  }

 private:
  // `value` combined by `op` over every rank, on every rank.
  template <class T>
  T all_reduced(T value, MPI_Datatype type, MPI_Op op) {
    T out{};
    check(MPI_Allreduce(&value, &out, 1, type, op, comm_), "MPI_Allreduce");
    return out;
  }

  // Calls f(pointer, length) for each piece of `data` in order: full chunks, then the remainder.
  template <class F>
  void for_each_piece(std::span<const std::byte> data, F&& f) const {
    std::size_t at = 0;
    while (data.size() - at >= chunk_) {
      f(data.data() + at, chunk_);
      at += chunk_;
    }
    f(data.data() + at, data.size() - at);
  }

  // One posted operation. Its message moves piece by piece as in send() and receive(), each
  // next piece posted when the previous one completes (in progress(), whoever waits).
  struct Operation {
    bool in_use = false;
    bool receive = false;
    bool complete = false;
    int peer = 0, tag = 0;
    const std::byte* send_data = nullptr;
    std::byte* receive_data = nullptr;
    std::size_t size = 0;   // a send's length; a receive's capacity
    std::size_t done = 0;   // bytes moved by completed pieces
    std::size_t piece = 0;  // the length of the piece in flight (sends)
    // A strided message moves in pieces of whole blocks, as many as fit the chunk (or, for a
    // block longer than the chunk, one block in pieces of the chunk): both sides know the layout,
    // so they cut it alike, and it ends after its last block (or a piece that came short).
    bool strided = false;
    StridedBytes layout;
    std::size_t block = 0;         // the first block of the piece in flight
    std::size_t block_offset = 0;  // where in that block the piece starts (blocks beyond the chunk)
    std::size_t piece_blocks = 0;  // whole blocks in the piece in flight (0: part of one block)
  };

  void post_strided_piece(RequestHandle h) {
    Operation& op = ops_[static_cast<std::size_t>(h)];
    const StridedBytes& l = op.layout;
    std::size_t offset = op.block * l.stride_bytes + op.block_offset;
    MPI_Datatype type = MPI_BYTE;
    int count = 0;
    op.piece_blocks = 0;
    if (op.block < l.count && l.block_bytes > chunk_) {
      op.piece = std::min(chunk_, l.block_bytes - op.block_offset);
      count = as_int(op.piece);
    } else if (op.block < l.count) {
      op.piece_blocks = std::min(chunk_ / std::max<std::size_t>(l.block_bytes, 1), l.count - op.block);
      op.piece = op.piece_blocks * l.block_bytes;
      if (l.stride_bytes == l.block_bytes || op.piece_blocks == 1) {
        count = as_int(op.piece);
      } else {
        // Made for this piece and freed once posted (MPI keeps it while the piece is in flight);
        // the layouts of cropped pieces change from frame to frame, so none is kept.
        check(MPI_Type_create_hvector(as_int(op.piece_blocks), as_int(l.block_bytes),
                                      static_cast<MPI_Aint>(l.stride_bytes), MPI_BYTE, &type),
              "MPI_Type_create_hvector");
        check(MPI_Type_commit(&type), "MPI_Type_commit");
        count = 1;
      }
    } else {
      op.piece = 0;  // an empty message still travels, as one empty piece
      offset = 0;
    }
    MPI_Request* request = &active_[static_cast<std::size_t>(h)];
    if (op.receive)
      check(MPI_Irecv(op.receive_data + offset, count, type, op.peer, op.tag, comm_, request), "MPI_Irecv");
    else
      check(MPI_Isend(op.send_data + offset, count, type, op.peer, op.tag, comm_, request), "MPI_Isend");
    if (type != MPI_BYTE) check(MPI_Type_free(&type), "MPI_Type_free");
  }

  // After a strided piece of `moved` bytes: whether the message is complete.
  bool strided_piece_done(Operation& op, std::size_t moved) {
    if (moved < op.piece || op.block >= op.layout.count) return true;
    if (op.piece_blocks > 0) {
      op.block += op.piece_blocks;
    } else if ((op.block_offset += moved) == op.layout.block_bytes) {
      op.block_offset = 0;
      ++op.block;
    }
    return op.block >= op.layout.count;
  }

  RequestHandle new_operation(bool receive, int peer, int tag, std::size_t size) {
    RequestHandle h;
    if (!free_ops_.empty()) {
      h = free_ops_.back();
      free_ops_.pop_back();
    } else {
      h = static_cast<RequestHandle>(ops_.size());
      ops_.emplace_back();
      active_.push_back(MPI_REQUEST_NULL);
    }
    Operation& op = ops_[static_cast<std::size_t>(h)];
    op = Operation{};
    op.in_use = true;
    op.receive = receive;
    op.peer = peer;
    op.tag = tag;
    op.size = size;
    return h;
  }

  void post_piece(RequestHandle h) {
    Operation& op = ops_[static_cast<std::size_t>(h)];
    if (op.strided) return post_strided_piece(h);
    op.piece = std::min(chunk_, op.size - op.done);
    MPI_Request* request = &active_[static_cast<std::size_t>(h)];
    if (op.receive)
      check(MPI_Irecv(op.receive_data + op.done, as_int(op.piece), MPI_BYTE, op.peer, op.tag, comm_, request),
            "MPI_Irecv");
    else
      check(MPI_Isend(op.send_data + op.done, as_int(op.piece), MPI_BYTE, op.peer, op.tag, comm_, request),
            "MPI_Isend");
  }

  // Waits for any piece in flight and moves its operation on: done, or its next piece posted.
  void progress() {
    int index = MPI_UNDEFINED;
    MPI_Status status;
    check(MPI_Waitany(static_cast<int>(active_.size()), active_.data(), &index, &status), "MPI_Waitany");
    if (index == MPI_UNDEFINED) throw std::logic_error("wait on requests of which none is in flight");
    advance(index, status);
  }

  // As progress() for a piece that has already finished; false when none has.
  bool progress_if_done() {
    int index = MPI_UNDEFINED, done = 0;
    MPI_Status status;
    check(MPI_Testany(static_cast<int>(active_.size()), active_.data(), &index, &done, &status), "MPI_Testany");
    if (!done || index == MPI_UNDEFINED) return false;
    advance(index, status);
    return true;
  }

  void advance(RequestHandle h, const MPI_Status& status) {
    Operation& op = ops_[static_cast<std::size_t>(h)];
    std::size_t moved = op.piece;
    if (op.receive) {
      int count = 0;
      check(MPI_Get_count(&status, MPI_BYTE, &count), "MPI_Get_count");
      moved = static_cast<std::size_t>(count);
    }
    op.done += moved;
    if (op.strided ? strided_piece_done(op, moved) : moved < chunk_) op.complete = true;
    else post_piece(h);
  }

  std::size_t chunk_;
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  std::vector<MPI_Request> requests_;
  std::vector<Operation> ops_;       // indexed by handle
  std::vector<MPI_Request> active_;  // active_[h]: the piece in flight of ops_[h], or null
  std::vector<RequestHandle> free_ops_;
};

}  // namespace

std::optional<MPI_Comm> mpi_comm_of(const Communicator& comm) {
  if (const auto* mpi = dynamic_cast<const MpiCommunicator*>(&comm)) return mpi->handle();
  return std::nullopt;
}

MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
}

MpiSession::~MpiSession() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

void finalize_mpi_within(std::chrono::milliseconds grace, int code) {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized) return;
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  std::thread watchdog([&] {
    std::unique_lock lock(mutex);
    if (finished.wait_for(lock, grace, [&] { return done; })) return;
    std::fflush(stdout);
    std::fflush(stderr);
    std::_Exit(code);
  });
  MPI_Finalize();
  {
    const std::lock_guard lock(mutex);
    done = true;
  }
  finished.notify_one();
  watchdog.join();
}

std::unique_ptr<Communicator> make_world_communicator(std::size_t chunk_bytes) {
  return std::make_unique<MpiCommunicator>(chunk_bytes);
}

// The caller's communicator (sortlast/comm/mpi_comm.hpp).
std::unique_ptr<Communicator> make_communicator(MPI_Comm base, std::size_t chunk_bytes) {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) throw std::runtime_error("MPI is not initialised: call MPI_Init before making a compositor");
  return std::make_unique<MpiCommunicator>(base, chunk_bytes);
}

}  // namespace sortlast
