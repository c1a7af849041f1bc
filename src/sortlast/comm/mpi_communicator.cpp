#include "sortlast/comm/mpi_communicator.hpp"

#include <mpi.h>

#include <climits>
#include <cstdio>
#include <stdexcept>

namespace sortlast {
namespace {

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI call failed: ") + what);
}

int to_int_count(std::size_t n) {
  if (n > static_cast<std::size_t>(INT_MAX))
    throw std::length_error("message of " + std::to_string(n) + " bytes exceeds MPI's int count");
  return static_cast<int>(n);
}

class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator() {
    check(MPI_Comm_dup(MPI_COMM_WORLD, &comm_), "MPI_Comm_dup");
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

  void exchange(std::span<const Outgoing> outgoing, std::span<const int> sources,
                std::span<Bytes> received, int tag) override {
    if (received.size() != sources.size()) throw std::logic_error("exchange: one buffer per source");
    requests_.assign(outgoing.size(), MPI_REQUEST_NULL);
    for (std::size_t i = 0; i < outgoing.size(); ++i)
      check(MPI_Isend(outgoing[i].data.data(), to_int_count(outgoing[i].data.size()), MPI_BYTE,
                      outgoing[i].peer, tag, comm_, &requests_[i]),
            "MPI_Isend");
    for (std::size_t i = 0; i < sources.size(); ++i) receive(sources[i], received[i], tag);
    check(MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE),
          "MPI_Waitall");
  }

  void send(int peer, std::span<const std::byte> data, int tag) override {
    check(MPI_Send(data.data(), to_int_count(data.size()), MPI_BYTE, peer, tag, comm_), "MPI_Send");
  }

  void receive(int peer, Bytes& into, int tag) override {
    MPI_Message message;
    MPI_Status status;
    check(MPI_Mprobe(peer, tag, comm_, &message, &status), "MPI_Mprobe");
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    into.resize(static_cast<std::size_t>(count));
    check(MPI_Mrecv(into.data(), count, MPI_BYTE, &message, MPI_STATUS_IGNORE), "MPI_Mrecv");
  }

  void gather(std::span<const std::byte> mine, std::vector<Bytes>& all, int root) override {
    int n = to_int_count(mine.size());
    std::vector<int> counts(rank_ == root ? size_ : 0), offsets;
    check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, root, comm_), "MPI_Gather");
    Bytes flat;
    if (rank_ == root) {
      offsets.resize(size_);
      long long total = 0;
      for (int r = 0; r < size_; ++r) {
        offsets[r] = static_cast<int>(total);
        total += counts[r];
      }
      if (total > INT_MAX) throw std::length_error("gather of more than 2 GiB");
      flat.resize(static_cast<std::size_t>(total));
    }
    check(MPI_Gatherv(mine.data(), n, MPI_BYTE, flat.data(), counts.data(), offsets.data(), MPI_BYTE,
                      root, comm_),
          "MPI_Gatherv");
    all.clear();
    if (rank_ != root) return;
    all.resize(size_);
    for (int r = 0; r < size_; ++r)
      all[r].assign(flat.begin() + offsets[r], flat.begin() + offsets[r] + counts[r]);
  }

  void broadcast(Bytes& data, int root) override {
    long long n = static_cast<long long>(data.size());
    check(MPI_Bcast(&n, 1, MPI_LONG_LONG, root, comm_), "MPI_Bcast");
    data.resize(static_cast<std::size_t>(n));
    check(MPI_Bcast(data.data(), to_int_count(data.size()), MPI_BYTE, root, comm_), "MPI_Bcast");
  }

  double max(double value) override {
    double out = 0;
    check(MPI_Allreduce(&value, &out, 1, MPI_DOUBLE, MPI_MAX, comm_), "MPI_Allreduce");
    return out;
  }
  std::int64_t max(std::int64_t value) override {
    std::int64_t out = 0;
    check(MPI_Allreduce(&value, &out, 1, MPI_INT64_T, MPI_MAX, comm_), "MPI_Allreduce");
    return out;
  }
  std::int64_t min(std::int64_t value) override {
    std::int64_t out = 0;
    check(MPI_Allreduce(&value, &out, 1, MPI_INT64_T, MPI_MIN, comm_), "MPI_Allreduce");
    return out;
  }
  void barrier() override { check(MPI_Barrier(comm_), "MPI_Barrier"); }

  [[noreturn]] void abort(const std::string& message, int code) override {
    std::fprintf(stderr, "sortlast: error: %s\n", message.c_str());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::abort();
  }

 private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  std::vector<MPI_Request> requests_;
};

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
}

MpiSession::~MpiSession() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

std::unique_ptr<Communicator> make_world_communicator() { return std::make_unique<MpiCommunicator>(); }

}  // namespace sortlast
