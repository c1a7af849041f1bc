// The driver: carries out a schedule's plan with an encoding over the communicator, measuring
// every stage, then assembles the final image on rank 0.
#include "sortlast/composite/compositor.hpp"

#include <numeric>
#include <stdexcept>

#include "sortlast/composite/fault_injection.hpp"
#include "sortlast/composite/gather.hpp"
#include "sortlast/composite/serial_reference.hpp"
#include "sortlast/composite/stopwatch.hpp"
#include "sortlast/encode/encoding.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {
namespace {

constexpr int kStageTagBase = 1000;

std::vector<int> resolve_order(const CompositeOptions& options, int ranks) {
  std::vector<int> order = options.order;
  if (order.empty()) {
    order.resize(static_cast<std::size_t>(ranks));
    std::iota(order.begin(), order.end(), 0);
  }
  positions_of(order, ranks);  // throws unless a permutation
  return order;
}

// Rank 0 places every rank's final piece (sent with the full encoding) into `image`.
template <class P>
double gather_image(Communicator& comm, Image<P>& image, ScheduleKind schedule, const std::vector<int>& order,
                    const Region& mine) {
  Stopwatch clock;
  Bytes piece;
  FullEncoding::encode(image, mine, piece);
  std::vector<Bytes> pieces;
  comm.gather(piece, pieces, 0);
  if (comm.rank() == 0) {
    for (int r = 1; r < comm.size(); ++r) {
      const Region theirs = make_plan(schedule, image.width(), image.height(), order, r).result;
      FullEncoding::decode(pieces[r], image, theirs, Combine::replace);
    }
  }
  return clock.lap();
}

}  // namespace

template <class P>
CompositeResult<P> composite(Communicator& comm, Image<P> local, const CompositeOptions& options) {
  const std::vector<int> order = resolve_order(options, comm.size());
  const Method& method = options.method;
  if (method.serial) return serial_composite(comm, std::move(local), order);

  const EncodingKind encoding = method.encoding;
  if (uses_rect(encoding) && (local.width() > kMaxRectCoordinate || local.height() > kMaxRectCoordinate))
    throw std::invalid_argument("method '" + method_name(method) + "' sends 16-bit rectangle coordinates; the image of " +
                                std::to_string(local.width()) + "x" + std::to_string(local.height()) +
                                " exceeds 65535 on a side");
  const Plan plan = make_plan(method.schedule, local.width(), local.height(), order, comm.rank());

  CompositeResult<P> result;
  result.stats.rank = comm.rank();

  // A rectangle known to hold every non-blank pixel this rank owns. The rectangle encodings find
  // it once over the whole subimage, then keep it up to date in O(1) per stage (the paper's BSBR).
  Rect bounds = local.bounds();
  double t_initial_bounds = 0;
  if (uses_rect(encoding)) {
    Stopwatch clock;
    bounds = bounding_rect(local);
    t_initial_bounds = clock.lap();
  }

  std::vector<Bytes> outgoing_bytes;
  std::vector<Outgoing> outgoing;
  std::vector<int> sources;
  std::vector<Bytes> incoming;
  for (std::size_t k = 0; k < plan.rounds.size(); ++k) {
    const Round& round = plan.rounds[k];
    inject_fault_if_asked(comm.rank(), static_cast<int>(k) + 1);
    StageStats stage;
    Stopwatch clock;

    outgoing_bytes.resize(round.sends.size());
    outgoing.clear();
    for (std::size_t i = 0; i < round.sends.size(); ++i) {
      outgoing_bytes[i].clear();
      encode(encoding, local, round.sends[i].region, bounds, outgoing_bytes[i]);
      outgoing.push_back({round.sends[i].peer, outgoing_bytes[i]});
      stage.bytes_sent += static_cast<std::int64_t>(outgoing_bytes[i].size());
    }
    stage.messages_sent = static_cast<std::int64_t>(outgoing.size());
    bounds = intersect(bounds, round.keep.rect);
    stage.t_encode = clock.lap() + (k == 0 ? t_initial_bounds : 0);

    sources.clear();
    for (const Transfer& t : round.receives) sources.push_back(t.peer);
    incoming.resize(sources.size());
    comm.exchange(outgoing, sources, incoming, kStageTagBase + static_cast<int>(k));
    stage.t_comm = clock.lap();

    for (std::size_t i = 0; i < round.receives.size(); ++i) {
      const Transfer& t = round.receives[i];
      const Combine mode = t.peer_in_front ? Combine::incoming_in_front : Combine::incoming_behind;
      Decoded d;
      try {
        d = decode(encoding, incoming[i], local, t.region, mode);
      } catch (const WireError& e) {
        throw WireError("stage " + std::to_string(k + 1) + ": message from rank " + std::to_string(t.peer) + ": " + e.what());
      }
      bounds = unite(bounds, d.bounds);
      stage.pixels_composited += d.pixels;
      stage.bytes_received += static_cast<std::int64_t>(incoming[i].size());
    }
    stage.t_composite = clock.lap();
    result.stats.stages.push_back(stage);
  }

  result.stats.t_gather = gather_image(comm, local, method.schedule, order, plan.result);
  if (comm.rank() == 0) result.image = std::move(local);
  gather_statistics(comm, result);
  return result;
}

template CompositeResult<GA64> composite(Communicator&, Image<GA64>, const CompositeOptions&);
template CompositeResult<RGBA32> composite(Communicator&, Image<RGBA32>, const CompositeOptions&);
template CompositeResult<GA32> composite(Communicator&, Image<GA32>, const CompositeOptions&);
template CompositeResult<RGBA8> composite(Communicator&, Image<RGBA8>, const CompositeOptions&);

}  // namespace sortlast
