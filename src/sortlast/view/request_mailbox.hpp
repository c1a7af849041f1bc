// The one-slot mailbox between the page's messages and rank 0's frame loop: the newest render
// replaces one that has not started, settings merge, the newest transfer function and step win.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>

#include "sortlast/view/messages.hpp"

namespace sortlast::view {

class RequestMailbox {
 public:
  // Leaves `message` for the next take(), replacing the render, transfer function or step waiting
  // there (a replaced render is counted as superseded); latency reports are not requests and
  // are ignored. No effect once closed.
  void post(const ClientMessage& message);
  // Forgets a waiting render (its page went away); settings and transfer functions stay.
  void drop_render();

  // Waits up to `timeout` for something to be posted, then empties the mailbox into one
  // request; nullopt on timeout or once closed.
  std::optional<FrameRequest> take(std::chrono::milliseconds timeout);

  // Wakes every take() for good.
  void close();
  bool closed() const;
  // Renders replaced before the frame loop took them.
  std::int64_t superseded() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable posted_;
  FrameRequest waiting_;
  bool closed_ = false;
  std::int64_t superseded_ = 0;
};

}  // namespace sortlast::view
