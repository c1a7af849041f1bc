#include "sortlast/composite/serial_reference.hpp"

#include "sortlast/composite/gather.hpp"
#include "sortlast/base/clock.hpp"
#include "sortlast/encode/wire.hpp"

namespace sortlast {

template <class P>
CompositeResult<P> serial_composite(Communicator& comm, Image<P> local, const std::vector<int>& order) {
  constexpr int kTag = 101;
  CompositeResult<P> result;
  result.stats.rank = comm.rank();
  StageStats stage;
  const auto bytes = static_cast<std::int64_t>(local.pixels().size() * sizeof(P));

  if (comm.rank() != 0) {
    Stopwatch clock;
    comm.send(0, std::as_bytes(std::span(local.pixels())), kTag);
    stage.t_comm = clock.lap();
    stage.bytes_sent = bytes;
    stage.messages_sent = 1;
  } else {
    Image<P> accumulated(local.width(), local.height());
    Bytes incoming;
    for (int r : order) {
      const std::byte* pixels = reinterpret_cast<const std::byte*>(local.data());
      if (r != 0) {
        Stopwatch clock;
        comm.receive(r, incoming, kTag);
        stage.t_comm += clock.lap();
        if (incoming.size() != static_cast<std::size_t>(bytes))
          throw std::runtime_error("serial: rank " + std::to_string(r) + " sent an image of " +
                                   std::to_string(incoming.size()) + " bytes, expected " + std::to_string(bytes));
        stage.bytes_received += bytes;
        pixels = incoming.data();
      }
      Stopwatch clock;
      combine_span<P, P, Combine::incoming_behind>(accumulated.data(), Span{0, accumulated.pixel_count(), 1}, pixels);
      stage.t_composite += clock.lap();
      stage.pixels_composited += accumulated.pixel_count();
    }
    result.image = std::move(accumulated);
  }
  result.stats.stages.push_back(stage);
  gather_statistics(comm, result);
  return result;
}

template CompositeResult<GA64> serial_composite(Communicator&, Image<GA64>, const std::vector<int>&);
template CompositeResult<RGBA32> serial_composite(Communicator&, Image<RGBA32>, const std::vector<int>&);
template CompositeResult<GA32> serial_composite(Communicator&, Image<GA32>, const std::vector<int>&);
template CompositeResult<RGBA8> serial_composite(Communicator&, Image<RGBA8>, const std::vector<int>&);
template CompositeResult<RGBA8Floor> serial_composite(Communicator&, Image<RGBA8Floor>, const std::vector<int>&);
template CompositeResult<RGBAZ32> serial_composite(Communicator&, Image<RGBAZ32>, const std::vector<int>&);

}  // namespace sortlast
