#include "sortlast/view/request_mailbox.hpp"

#include <algorithm>

#include <utility>
#include <variant>

namespace sortlast::view {

namespace {

bool empty(const FrameRequest& r) { return !r.step && !r.settings && !r.transfer && !r.render; }

}  // namespace

void RequestMailbox::post(const ClientMessage& message) {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;
    if (const auto* render = std::get_if<RenderRequest>(&message)) {
      if (waiting_.render) ++superseded_;
      waiting_.render = *render;
    } else if (const auto* transfer = std::get_if<TransferRequest>(&message)) {
      waiting_.transfer = *transfer;
    } else if (const auto* step = std::get_if<StepRequest>(&message)) {
      waiting_.step = *step;
    } else if (const auto* settings = std::get_if<SettingsRequest>(&message)) {
      SettingsRequest merged = waiting_.settings.value_or(SettingsRequest{});
      // A later value of a setting replaces the earlier one; the others wait with it.
      for (const auto& [name, text] : settings->values) {
        auto at = std::find_if(merged.values.begin(), merged.values.end(), [&](const auto& v) { return v.first == name; });
        if (at == merged.values.end()) merged.values.emplace_back(name, text);
        else at->second = text;
      }
      std::sort(merged.values.begin(), merged.values.end());  // by name, as parsed messages are
      waiting_.settings = merged;
    } else {
      return;
    }
  }
  posted_.notify_all();
}

void RequestMailbox::drop_render() {
  std::lock_guard lock(mutex_);
  waiting_.render.reset();
}

std::optional<FrameRequest> RequestMailbox::take(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!posted_.wait_for(lock, timeout, [&] { return closed_ || !empty(waiting_); }) || closed_) return std::nullopt;
  return std::exchange(waiting_, FrameRequest{});
}

void RequestMailbox::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  posted_.notify_all();
}

bool RequestMailbox::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

std::int64_t RequestMailbox::superseded() const {
  std::lock_guard lock(mutex_);
  return superseded_;
}

}  // namespace sortlast::view
