#include "sortlast/composite/simulator.hpp"

#include <map>
#include <numeric>
#include <stdexcept>

#include "sortlast/composite/rank_compositor.hpp"
#include "sortlast/composite/wire_pixel.hpp"

namespace sortlast {
namespace {

// The reference `serial` for virtual ranks: everything composited front to back by rank 0.
template <class P>
SimulationResult<P> simulate_serial(std::vector<Image<P>>& subimages, std::vector<int> order) {
  const int ranks = static_cast<int>(subimages.size());
  if (order.empty()) {
    order.resize(static_cast<std::size_t>(ranks));
    std::iota(order.begin(), order.end(), 0);
  }
  positions_of(order, ranks);
  SimulationResult<P> out;
  out.image = Image<P>(subimages[0].width(), subimages[0].height());
  out.all.resize(static_cast<std::size_t>(ranks));
  const auto bytes = static_cast<std::int64_t>(out.image.pixels().size() * sizeof(P));
  for (int r = 0; r < ranks; ++r) {
    out.all[r].rank = r;
    out.all[r].stages.resize(1);
    if (r != 0) {
      out.all[r].stages[0].bytes_sent = bytes;
      out.all[r].stages[0].messages_sent = 1;
      out.all[0].stages[0].bytes_received += bytes;
      out.all[0].stages[0].messages_received += 1;
    }
  }
  Stopwatch clock;
  for (int r : order) {
    const auto* src = reinterpret_cast<const std::byte*>(subimages[r].data());
    combine_span<P, P, Combine::incoming_behind>(out.image.data(), Span{0, out.image.pixel_count(), 1}, src);
    out.all[0].stages[0].pixels_composited += out.image.pixel_count();
  }
  out.all[0].stages[0].t_composite = clock.lap();
  out.summary = summarize(out.all);
  return out;
}

template <class P, class W>
SimulationResult<P> run_virtual_ranks(std::vector<Image<P>>& subimages, const std::vector<Plan>& plans,
                                      EncodingKind encoding) {
  const int ranks = static_cast<int>(subimages.size());
  const std::int64_t width = subimages[0].width(), height = subimages[0].height();
  std::vector<RankCompositor<P, W>> compositors;
  compositors.reserve(static_cast<std::size_t>(ranks));
  for (int r = 0; r < ranks; ++r) compositors.emplace_back(std::move(subimages[r]), plans[r], encoding, r);

  const std::size_t rounds = plans.empty() ? 0 : plans[0].rounds.size();
  std::vector<std::vector<Bytes>> sent(static_cast<std::size_t>(ranks));
  std::vector<Bytes> incoming;
  for (std::size_t k = 0; k < rounds; ++k) {
    for (int r = 0; r < ranks; ++r) compositors[r].encode_round(k, sent[r]);
    for (int r = 0; r < ranks; ++r) {
      const Round& round = compositors[r].round(k);
      incoming.resize(round.receives.size());
      for (std::size_t i = 0; i < round.receives.size(); ++i) {
        const int from = round.receives[i].peer;
        const Round& theirs = compositors[from].round(k);
        std::size_t j = 0;
        while (j < theirs.sends.size() && theirs.sends[j].peer != r) ++j;
        if (j == theirs.sends.size())
          throw std::logic_error("round " + std::to_string(k + 1) + ": rank " + std::to_string(r) +
                                 " expects a message rank " + std::to_string(from) + " does not send");
        incoming[i] = std::move(sent[from][j]);
      }
      compositors[r].composite_round(k, incoming);
    }
  }

  SimulationResult<P> out;
  out.image = Image<P>(width, height);
  for (int r = 0; r < ranks; ++r) {
    const Region& piece = compositors[r].result();
    const Image<P>& image = compositors[r].image();
    for_each_span(piece, piece.rect, width, [&](const Span& s) {
      for (std::int64_t i = 0; i < s.count; ++i) out.image.data()[s.start + i * s.step] = image.data()[s.start + i * s.step];
    });
    out.all.push_back(compositors[r].stats());
  }
  out.summary = summarize(out.all);
  return out;
}

}  // namespace

template <class P>
SimulationResult<P> simulate(std::vector<Image<P>> subimages, const CompositeOptions& options) {
  if (subimages.empty()) throw std::invalid_argument("nothing to simulate: no subimages");
  for (const Image<P>& s : subimages)
    if (s.width() != subimages[0].width() || s.height() != subimages[0].height())
      throw std::invalid_argument("subimages of different sizes");
  if (options.method.serial) return simulate_serial(subimages, options.order);
  const int ranks = static_cast<int>(subimages.size());
  const std::vector<Plan> plans =
      plans_for(options, ranks, subimages[0].width(), subimages[0].height(), FormatOf<P>::value);
  return visit_wire<P>(options.wire, [&](auto wire) {
    return run_virtual_ranks<P, decltype(wire)>(subimages, plans, options.method.encoding);
  });
}

template SimulationResult<GA64> simulate(std::vector<Image<GA64>>, const CompositeOptions&);
template SimulationResult<RGBA32> simulate(std::vector<Image<RGBA32>>, const CompositeOptions&);
template SimulationResult<GA32> simulate(std::vector<Image<GA32>>, const CompositeOptions&);
template SimulationResult<RGBA8> simulate(std::vector<Image<RGBA8>>, const CompositeOptions&);

}  // namespace sortlast
