#include "sortlast/composite/simulator.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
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

// The ranks that exchange messages in one round, as groups closed under that round's sends and
// receives (pairs in binary swap, k ranks in a radix-k round, everyone in direct send). A group's
// round depends on nothing outside it, so the simulator can finish one group before starting the
// next and hold only that group's messages.
std::vector<std::vector<int>> exchange_groups(const std::vector<Plan>& plans, std::size_t k) {
  const int ranks = static_cast<int>(plans.size());
  std::vector<int> parent(static_cast<std::size_t>(ranks));
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int r) {
    while (parent[r] != r) r = parent[r] = parent[parent[r]];
    return r;
  };
  for (int r = 0; r < ranks; ++r)
    for (const Transfer& t : plans[r].rounds[k].sends) parent[root(r)] = root(t.peer);
  std::vector<std::vector<int>> groups;
  std::vector<int> index(static_cast<std::size_t>(ranks), -1);
  for (int r = 0; r < ranks; ++r) {
    int& g = index[root(r)];
    if (g < 0) {
      g = static_cast<int>(groups.size());
      groups.emplace_back();
    }
    groups[g].push_back(r);
  }
  return groups;
}

template <class P, class W>
SimulationResult<P> run_virtual_ranks(std::vector<Image<P>>& subimages, const std::vector<Plan>& plans,
                                      EncodingKind encoding, PagePolicy pages) {
  const int ranks = static_cast<int>(subimages.size());
  const std::int64_t width = subimages[0].width(), height = subimages[0].height();
  // Each virtual rank's compositor works on its subimage; its layout decides the order the
  // rounds run in, as the MPI driver's does. A compositor whose rounds run in a buffer of its
  // own (an interleaved layout's row) has read the subimage into it, so the subimage goes.
  std::vector<RankCompositor<P, W>> compositors;
  compositors.reserve(static_cast<std::size_t>(ranks));
  for (int r = 0; r < ranks; ++r) {
    compositors.emplace_back(subimages[r], width, height, plans[r], encoding, r, r > 0 ? &compositors[0] : nullptr);
    compositors.back().start_frame();
    if (&compositors.back().buffer() != &subimages[r]) subimages[r] = Image<P>();
  }

  // The encodings that write blank pixels into the receiver's image (all of a region, or all of
  // a rectangle) would make every virtual rank hold whole regions.
  const double image_bytes = static_cast<double>(width) * static_cast<double>(height) * sizeof(P);
  const bool release = pages == PagePolicy::release || (pages == PagePolicy::automatic && writes_blank(encoding) &&
                                                        ranks * image_bytes > physical_memory_bytes() / 8);

  const std::size_t rounds = plans.empty() ? 0 : plans[0].rounds.size();
  std::vector<std::vector<Bytes>> sent(static_cast<std::size_t>(ranks));
  std::vector<Bytes> incoming;
  for (std::size_t k = 0; k < rounds; ++k) {
    for (const std::vector<int>& group : exchange_groups(plans, k)) {
      for (int r : group) compositors[r].encode_round(k, sent[r]);
      for (int r : group) {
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
        incoming.clear();
        if (release)
          for (const Transfer& t : round.receives) release_blank_pages(compositors[r].buffer(), t.region.rect);
      }
      for (int r : group) sent[r].clear();
    }
  }

  SimulationResult<P> out;
  out.image = Image<P>(width, height);
  // Every final piece into the image, in image order. Not timed, as the driver's gather is not
  // part of the rounds; an interleaved layout's restore goes into a new image here (first touch
  // of its pages), where the driver's goes into a working image kept across frames.
  for (int r = 0; r < ranks; ++r) {
    compositors[r].copy_result_to(out.image);
    out.all.push_back(compositors[r].stats());
  }
  out.summary = summarize(out.all);
  return out;
}

}  // namespace

double physical_memory_bytes() {
  return static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

template <class P>
void release_blank_pages(Image<P>& image, const Rect& area) {
  const std::size_t bytes = image.pixels().size() * sizeof(P);
  if (bytes < ZeroedAllocator<P>::kPagedBytes || area.empty()) return;
  static const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  auto* base = reinterpret_cast<std::byte*>(image.data());
  std::size_t done = 0;  // pages below this offset were looked at already
  for (std::int64_t y = area.y0; y < area.y1; ++y) {
    const auto first = static_cast<std::size_t>(y * image.width() + area.x0) * sizeof(P);
    const auto last = static_cast<std::size_t>(y * image.width() + area.x1) * sizeof(P);
    for (std::size_t at = std::max(first / page * page, done); at < last && at + page <= bytes; at += page) {
      std::uint64_t any = 0;
      for (std::size_t i = 0; i < page; i += sizeof(std::uint64_t)) {
        std::uint64_t word;
        std::memcpy(&word, base + at + i, sizeof(word));
        any |= word;
      }
      if (any == 0) madvise(base + at, page, MADV_DONTNEED);
      done = at + page;
    }
  }
}

template <class P>
SimulationResult<P> simulate(std::vector<Image<P>> subimages, const CompositeOptions& options, PagePolicy pages) {
  if (subimages.empty()) throw std::invalid_argument("nothing to simulate: no subimages");
  for (const Image<P>& s : subimages)
    if (s.width() != subimages[0].width() || s.height() != subimages[0].height())
      throw std::invalid_argument("subimages of different sizes");
  check_operator(options.op, FormatOf<P>::value);
  // The serial reference needs no clearing: nearest() never lets a blank pixel replace another
  // pixel, so the all-zero image it starts from keeps its blank pixels all zero.
  if (options.method.serial) return simulate_serial(subimages, options.order);
  if constexpr (operator_of<P> == Operator::depth)
    for (Image<P>& s : subimages) clear_blank_pixels(s.data(), s.pixel_count());
  const int ranks = static_cast<int>(subimages.size());
  // Parts by content: the plans the MPI driver's ranks make from their shared rectangles.
  std::vector<Rect> content;
  if (ranks > 1 && parts_by_content(options))
    for (const Image<P>& s : subimages) content.push_back(bounding_rect(s));
  const std::vector<Plan> plans =
      plans_for(options, ranks, subimages[0].width(), subimages[0].height(), FormatOf<P>::value, content);
  return visit_wire<P>(options.wire, [&](auto wire) {
    return run_virtual_ranks<P, decltype(wire)>(subimages, plans, options.method.encoding, pages);
  });
}

template void release_blank_pages(Image<GA64>&, const Rect&);
template void release_blank_pages(Image<RGBA32>&, const Rect&);
template void release_blank_pages(Image<GA32>&, const Rect&);
template void release_blank_pages(Image<RGBA8>&, const Rect&);
template void release_blank_pages(Image<RGBAZ32>&, const Rect&);

template SimulationResult<GA64> simulate(std::vector<Image<GA64>>, const CompositeOptions&, PagePolicy);
template SimulationResult<RGBA32> simulate(std::vector<Image<RGBA32>>, const CompositeOptions&, PagePolicy);
template SimulationResult<GA32> simulate(std::vector<Image<GA32>>, const CompositeOptions&, PagePolicy);
template SimulationResult<RGBA8> simulate(std::vector<Image<RGBA8>>, const CompositeOptions&, PagePolicy);
template SimulationResult<RGBAZ32> simulate(std::vector<Image<RGBAZ32>>, const CompositeOptions&, PagePolicy);

}  // namespace sortlast
