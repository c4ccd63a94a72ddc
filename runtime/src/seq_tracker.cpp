#include "myoflow/runtime/seq_tracker.hpp"

namespace myoflow::runtime {

SeqTracker::Result SeqTracker::observe(std::uint32_t stream_id, std::uint64_t seq) noexcept {
  ++clock_;
  Stream* slot = nullptr;
  Stream* oldest = &streams_[0];
  for (auto& s : streams_) {
    if (s.used && s.id == stream_id) {
      slot = &s;
      break;
    }
    if (!s.used || (oldest->used && s.last_use < oldest->last_use)) oldest = &s;
  }
  Result r;
  if (slot == nullptr) {
    // First message of a stream: whatever it missed before we subscribed is not a gap of ours.
    slot = oldest;
    *slot = Stream{stream_id, seq + 1, clock_, true};
    r.first = true;
    return r;
  }
  if (seq >= slot->next) {
    r.missing = seq - slot->next;
    gaps_ += r.missing;
  } else if (seq == 0) {
    r.restarted = true;
    r.missing = 1;
    ++gaps_;
    ++restarts_;
  } else {
    r.out_of_order = true;
    ++out_of_order_;
  }
  slot->next = seq + 1;
  slot->last_use = clock_;
  return r;
}

}  // namespace myoflow::runtime
