// The MPI driver: carries out this rank's plan with a RankCompositor, moving each round's
// messages over the communicator, then assembles the final image on rank 0.
#include "sortlast/composite/compositor.hpp"

#include <numeric>
#include <stdexcept>

#include "sortlast/composite/fault_injection.hpp"
#include "sortlast/composite/gather.hpp"
#include "sortlast/composite/rank_compositor.hpp"
#include "sortlast/composite/serial_reference.hpp"
#include "sortlast/composite/wire_pixel.hpp"

namespace sortlast {
namespace {

constexpr int kRoundTagBase = 1000;

std::vector<int> resolve_order(const CompositeOptions& options, int ranks) {
  std::vector<int> order = options.order;
  if (order.empty()) {
    order.resize(static_cast<std::size_t>(ranks));
    std::iota(order.begin(), order.end(), 0);
  }
  positions_of(order, ranks);  // throws unless a permutation
  return order;
}

// Rank 0 places every rank's final piece (sent as full compositing pixels) into `image`.
template <class P>
double gather_image(Communicator& comm, Image<P>& image, const std::vector<Plan>& plans, const Region& mine) {
  Stopwatch clock;
  Bytes piece;
  FullEncoding::encode<P>(image, mine, piece);
  std::vector<Bytes> pieces;
  comm.gather(piece, pieces, 0);
  if (comm.rank() == 0)
    for (int r = 1; r < comm.size(); ++r) FullEncoding::decode<P>(pieces[r], image, plans[r].result, Combine::replace);
  return clock.lap();
}

template <class P, class W>
CompositeResult<P> run_plan(Communicator& comm, Image<P> local, const std::vector<Plan>& plans, EncodingKind encoding) {
  RankCompositor<P, W> rank(std::move(local), plans[static_cast<std::size_t>(comm.rank())], encoding, comm.rank());
  std::vector<Bytes> outgoing_bytes;
  std::vector<Outgoing> outgoing;
  std::vector<int> sources;
  std::vector<Bytes> incoming;
  for (std::size_t k = 0; k < rank.rounds(); ++k) {
    inject_fault_if_asked(comm.rank(), static_cast<int>(k) + 1);
    const Round& round = rank.round(k);
    rank.encode_round(k, outgoing_bytes);
    outgoing.clear();
    for (std::size_t i = 0; i < round.sends.size(); ++i) outgoing.push_back({round.sends[i].peer, outgoing_bytes[i]});
    sources.clear();
    for (const Transfer& t : round.receives) sources.push_back(t.peer);
    incoming.resize(sources.size());
    Stopwatch clock;
    if (!outgoing.empty() || !sources.empty())
      comm.exchange(outgoing, sources, incoming, kRoundTagBase + static_cast<int>(k));
    rank.add_comm_time(k, clock.lap());
    rank.composite_round(k, incoming);
  }

  CompositeResult<P> result;
  result.stats = rank.stats();
  result.stats.t_gather = gather_image(comm, rank.image(), plans, rank.result());
  if (comm.rank() == 0) result.image = std::move(rank.image());
  gather_statistics(comm, result);
  return result;
}

}  // namespace

ScheduleOptions schedule_options(const CompositeOptions& options) {
  return ScheduleOptions{options.method.schedule, options.remainder, options.radix};
}

std::vector<Plan> plans_for(const CompositeOptions& options, int ranks, std::int64_t width, std::int64_t height,
                            PixelFormat format) {
  const Method& method = options.method;
  check_operator(options.op, format);
  if (uses_rect(method.encoding) && (width > kMaxRectCoordinate || height > kMaxRectCoordinate))
    throw std::invalid_argument("method '" + method_name(method) + "' sends 16-bit rectangle coordinates; the image of " +
                                std::to_string(width) + "x" + std::to_string(height) + " exceeds 65535 on a side");
  visit_format(format, [&](auto pixel) { visit_wire<decltype(pixel)>(options.wire, [](auto) {}); });
  return make_plans(schedule_options(options), width, height, resolve_order(options, ranks));
}

template <class P>
CompositeResult<P> composite(Communicator& comm, Image<P> local, const CompositeOptions& options) {
  check_operator(options.op, FormatOf<P>::value);
  if constexpr (operator_of<P> == Operator::depth) clear_blank_pixels(local.data(), local.pixel_count());
  if (options.method.serial) return serial_composite(comm, std::move(local), resolve_order(options, comm.size()));
  const std::vector<Plan> plans = plans_for(options, comm.size(), local.width(), local.height(), FormatOf<P>::value);
  return visit_wire<P>(options.wire, [&](auto wire) {
    return run_plan<P, decltype(wire)>(comm, std::move(local), plans, options.method.encoding);
  });
}

template CompositeResult<GA64> composite(Communicator&, Image<GA64>, const CompositeOptions&);
template CompositeResult<RGBA32> composite(Communicator&, Image<RGBA32>, const CompositeOptions&);
template CompositeResult<GA32> composite(Communicator&, Image<GA32>, const CompositeOptions&);
template CompositeResult<RGBA8> composite(Communicator&, Image<RGBA8>, const CompositeOptions&);
template CompositeResult<RGBAZ32> composite(Communicator&, Image<RGBAZ32>, const CompositeOptions&);

}  // namespace sortlast
