#pragma once
// Gap detection on one input: every publisher numbers its messages 0, 1, 2, ... per stream, so a
// jump forward is that many messages lost and a step back a duplicating source. A step back to
// seq 0 is a publisher that restarted (a stage killed and respawned): what it held and what its
// own input carried while it was down is lost, how much is not knowable from a sequence that
// starts again, so the restart counts as one gap (at least one message is missing) and a restart.

#include <array>
#include <cstdint>

namespace myoflow::runtime {

class SeqTracker {
 public:
  struct Result {
    std::uint64_t missing = 0;  // messages skipped before this one
    bool out_of_order = false;  // seq at or below one already seen (not 0): a duplicate
    bool restarted = false;     // seq 0 after later ones: the publisher restarted (missing = 1)
    bool first = false;         // the first message seen of this stream
  };

  /// Records seq of stream_id. Tracks up to 16 streams per input; the least recent is forgotten.
  /// The first message of a stream is no gap: a reader may join a stream late.
  Result observe(std::uint32_t stream_id, std::uint64_t seq) noexcept;
  /// Counts messages as missing that observe() could not know of, e.g. those a transport
  /// dropped from the queue before the first message of a stream was taken.
  void add_missing(std::uint64_t n) noexcept { gaps_ += n; }

  std::uint64_t gaps() const noexcept { return gaps_; }                 // messages missing in total
  std::uint64_t out_of_order() const noexcept { return out_of_order_; }
  std::uint64_t restarts() const noexcept { return restarts_; }       // publisher restarts seen

 private:
  struct Stream {
    std::uint32_t id = 0;
    std::uint64_t next = 0;
    std::uint64_t last_use = 0;
    bool used = false;
  };
  std::array<Stream, 16> streams_{};
  std::uint64_t clock_ = 0;
  std::uint64_t gaps_ = 0;
  std::uint64_t out_of_order_ = 0;
  std::uint64_t restarts_ = 0;
};

}  // namespace myoflow::runtime
