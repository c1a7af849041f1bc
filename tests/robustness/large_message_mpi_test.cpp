// Messages longer than MPI's int count travel in pieces (mpi_communicator.cpp). Here the pieces
// are made small so that every path of the splitting runs without gigabytes: exchange, send and
// receive, gather and broadcast at lengths around multiples of the piece size, and whole
// compositing runs over a small-piece communicator against the default one. One real message of
// more than 2^31 bytes runs only when SORTLAST_BIG_MESSAGE_TEST=1 (it needs about 9 GiB at P = 2).
#include <gtest/gtest.h>

#include <climits>
#include <cstdlib>
#include <numeric>

#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/composite/compositor.hpp"
#include "test_images.hpp"

namespace sortlast {
namespace {

constexpr std::size_t kPiece = 1000;

// The bytes rank `from` sends to rank `to` in a test, `n` of them.
Bytes payload(int from, int to, std::size_t n) {
  Bytes b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<std::byte>((i * 131 + static_cast<std::size_t>(from) * 7 + static_cast<std::size_t>(to)) & 0xff);
  return b;
}

const std::size_t kLengths[] = {0, 1, kPiece - 1, kPiece, kPiece + 1, 3 * kPiece, 3 * kPiece + 17};

TEST(LargeMessages, RefusesAChunkMPICannotCount) {
  EXPECT_THROW(checked_message_chunk(0), std::invalid_argument);
  EXPECT_THROW(checked_message_chunk(static_cast<std::size_t>(INT_MAX) + 1), std::invalid_argument);
  EXPECT_EQ(checked_message_chunk(static_cast<std::size_t>(INT_MAX)), static_cast<std::size_t>(INT_MAX));
  EXPECT_LE(kDefaultMessageChunk, static_cast<std::size_t>(INT_MAX));
}

TEST(LargeMessages, ExchangeWithEveryRankInPieces) {
  auto comm = make_world_communicator(kPiece);
  const int p = comm->size(), me = comm->rank();
  for (const std::size_t n : kLengths) {
    std::vector<Bytes> out(static_cast<std::size_t>(p));
    std::vector<Outgoing> outgoing;
    std::vector<int> sources;
    for (int r = 0; r < p; ++r) {
      if (r == me) continue;
      out[static_cast<std::size_t>(r)] = payload(me, r, n + static_cast<std::size_t>(r));
      outgoing.push_back({r, out[static_cast<std::size_t>(r)]});
      sources.push_back(r);
    }
    std::vector<Bytes> in(sources.size(), Bytes(5, std::byte{9}));  // stale contents must go
    comm->exchange(outgoing, sources, in, 77);
    for (std::size_t i = 0; i < sources.size(); ++i)
      EXPECT_EQ(in[i], payload(sources[i], me, n + static_cast<std::size_t>(me))) << "n " << n << " from " << sources[i];
  }
}

// Strided messages (the gather's pieces) cut into pieces of whole blocks, or a block longer
// than a piece cut into pieces itself: each lands at its blocks and nowhere between them.
TEST(LargeMessages, StridedMessagesInPiecesLandInPlace) {
  auto comm = make_world_communicator(kPiece);
  const int p = comm->size(), me = comm->rank();
  const int to = (me + 1) % p, from = (me + p - 1) % p;
  const StridedBytes layouts[] = {{16, 48, 200}, {1500, 2000, 3}, {kPiece, kPiece, 4}, {7, 7, 0}, {999, 1001, 2}};
  for (const StridedBytes& l : layouts) {
    const std::size_t extent = l.count == 0 ? 1 : (l.count - 1) * l.stride_bytes + l.block_bytes;
    const Bytes out = payload(me, to, extent);
    Bytes in(extent, std::byte{9});
    Communicator::RequestHandle h[2] = {comm->post_receive_strided(from, in.data(), l, 81),
                                        comm->post_send_strided(to, out.data(), l, 81)};
    std::size_t received = 0;
    for (;;) {
      const Communicator::Completion c = comm->wait_any(h);
      if (c.index == Communicator::kNoneCompleted) break;
      if (c.index == 0) received = c.bytes;
    }
    EXPECT_EQ(received, l.bytes()) << "block " << l.block_bytes;
    const Bytes sent = payload(from, me, extent);
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < extent; ++i) {
      const bool in_block = l.count > 0 && i % l.stride_bytes < l.block_bytes;
      wrong += in[i] != (in_block ? sent[i] : std::byte{9});
    }
    EXPECT_EQ(wrong, 0u) << "block " << l.block_bytes << " stride " << l.stride_bytes;
  }
}

// The non-blocking calls: every rank posts a receive from and a send to every other rank at
// once, with buffers larger than the messages, and collects them in whatever order they end.
TEST(LargeMessages, PostedSendsAndReceivesInPiecesCompleteInAnyOrder) {
  auto comm = make_world_communicator(kPiece);
  const int p = comm->size(), me = comm->rank();
  for (const std::size_t n : kLengths) {
    std::vector<Bytes> out(static_cast<std::size_t>(p)), in(static_cast<std::size_t>(p));
    std::vector<Communicator::RequestHandle> receives(static_cast<std::size_t>(p), Communicator::kNoRequest);
    std::vector<Communicator::RequestHandle> sends(static_cast<std::size_t>(p), Communicator::kNoRequest);
    for (int r = 0; r < p; ++r) {
      if (r == me) continue;
      const auto at = static_cast<std::size_t>(r);
      in[at].assign(n + static_cast<std::size_t>(me) + kPiece + 3, std::byte{9});  // room to spare
      receives[at] = comm->post_receive(r, in[at], 79);
    }
    for (int r = 0; r < p; ++r) {
      if (r == me) continue;
      const auto at = static_cast<std::size_t>(r);
      out[at] = payload(me, r, n + static_cast<std::size_t>(r));
      sends[at] = comm->post_send(r, out[at], 79);
    }
    int completed = 0;
    for (;;) {
      const Communicator::Completion c = comm->wait_any(receives);
      if (c.index == Communicator::kNoneCompleted) break;
      ++completed;
      const int from = static_cast<int>(c.index);
      ASSERT_EQ(c.bytes, n + static_cast<std::size_t>(me)) << "from " << from;
      in[c.index].resize(c.bytes);
      EXPECT_EQ(in[c.index], payload(from, me, n + static_cast<std::size_t>(me))) << "n " << n << " from " << from;
      EXPECT_EQ(receives[c.index], Communicator::kNoRequest);
    }
    EXPECT_EQ(completed, p - 1);
    comm->wait_all(sends);
    for (const auto h : sends) EXPECT_EQ(h, Communicator::kNoRequest);
  }
}

TEST(LargeMessages, SendAndReceiveInPieces) {
  auto comm = make_world_communicator(kPiece);
  if (comm->size() < 2) GTEST_SKIP() << "needs two ranks";
  for (const std::size_t n : kLengths) {
    if (comm->rank() == 0) comm->send(1, payload(0, 1, n), 78);
    if (comm->rank() == 1) {
      Bytes got;
      comm->receive(0, got, 78);
      EXPECT_EQ(got, payload(0, 1, n)) << "n " << n;
    }
  }
}

TEST(LargeMessages, GatherAndBroadcastInPieces) {
  for (const std::size_t piece : {kPiece, kDefaultMessageChunk}) {
    auto comm = make_world_communicator(piece);
    for (const std::size_t n : kLengths) {
      std::vector<Bytes> all;
      const Bytes mine = payload(comm->rank(), 0, n * static_cast<std::size_t>(comm->rank() + 1));
      comm->gather(mine, all, 0);
      if (comm->rank() == 0) {
        ASSERT_EQ(all.size(), static_cast<std::size_t>(comm->size()));
        for (int r = 0; r < comm->size(); ++r)
          EXPECT_EQ(all[static_cast<std::size_t>(r)], payload(r, 0, n * static_cast<std::size_t>(r + 1))) << "n " << n;
      } else {
        EXPECT_TRUE(all.empty());
      }
      Bytes data = comm->rank() == 0 ? payload(0, 0, n) : Bytes(3);
      comm->broadcast(data, 0);
      EXPECT_EQ(data, payload(0, 0, n)) << "n " << n;
    }
  }
}

template <class P>
void composite_in_pieces(const char* method_name) {
  auto small = make_world_communicator(kPiece);
  auto plain = make_world_communicator();
  const Image<P> mine = testing::random_sparse_image<P>(61, 37, 40u + static_cast<std::uint32_t>(small->rank()));
  CompositeOptions options;
  options.method = parse_method(method_name);
  const auto split = composite(*small, Image<P>(mine), options);
  const auto whole = composite(*plain, Image<P>(mine), options);
  if (small->rank() == 0) {
    ASSERT_EQ(split.image.pixels().size(), whole.image.pixels().size());
    EXPECT_TRUE(split.image.pixels() == whole.image.pixels()) << method_name;
  }
}

TEST(LargeMessages, CompositingOverPiecesGivesTheSameImage) {
  for (const char* m : {"bs", "bsbrc", "bsi-full", "radixk", "direct-rle"}) {
    composite_in_pieces<GA64>(m);
    composite_in_pieces<RGBA8>(m);
  }
}

// A real message past INT_MAX bytes between ranks 0 and 1, in the default 1 GiB pieces.
TEST(LargeMessages, MoreThanTwoGibibytesWhenAsked) {
  const char* big = std::getenv("SORTLAST_BIG_MESSAGE_TEST");
  if (big == nullptr || std::string(big) != "1") GTEST_SKIP() << "set SORTLAST_BIG_MESSAGE_TEST=1 (about 9 GiB)";
  auto comm = make_world_communicator();
  if (comm->size() != 2) GTEST_SKIP() << "runs at P = 2 only";
  const std::size_t n = (std::size_t{1} << 31) + 12345;
  const int peer = 1 - comm->rank();
  Bytes out(n);
  for (std::size_t i = 0; i < n; i += 4096) out[i] = static_cast<std::byte>((i >> 12) + static_cast<std::size_t>(comm->rank()));
  out[n - 1] = std::byte{0x5a};
  std::vector<Bytes> in(1);
  const Outgoing o{peer, out};
  const int source = peer;
  comm->exchange(std::span(&o, 1), std::span(&source, 1), in, 79);
  ASSERT_EQ(in[0].size(), n);
  for (std::size_t i = 0; i < n; i += 4096)
    ASSERT_EQ(in[0][i], static_cast<std::byte>((i >> 12) + static_cast<std::size_t>(peer))) << "byte " << i;
  EXPECT_EQ(in[0][n - 1], std::byte{0x5a});
}

}  // namespace
}  // namespace sortlast
