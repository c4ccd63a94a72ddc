#pragma once
// Transport: typed publishers and subscribers over iceoryx (C API) or Cyclone DDS (C API),
// chosen per edge. The contract is the same for both:
//
//   publisher:  auto loan = pub.loan();  fill *loan in place;  std::move(loan).publish();
//   subscriber: transport.wait(timeout);  while (auto in = sub.take()) { read *in; }
//
// A Loan is a chunk we must publish or give back; a Received is a chunk we must release. Both are
// move-only and give their chunk back on destruction, so a chunk can neither leak nor be
// released twice. Publishing stamps the header (schema version, per-publisher seq, the stage's
// t_out); taking refuses a foreign schema version and counts seq gaps. Nothing here allocates
// after setup. Not thread-safe: a Transport and its ports belong to one thread, except wake().

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/latency_histogram.hpp"
#include "myoflow/runtime/seq_tracker.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::runtime {

enum class Backend : std::uint8_t { iox, dds };
/// What happens when a subscriber's queue is full.
enum class Overflow : std::uint8_t {
  drop_oldest,  // the oldest queued message is dropped; the reader counts it as a seq gap
  block,        // the publisher waits for the consumer (iox only; DDS over shared memory cannot)
};

Backend parse_backend(std::string_view nick);    // "iox" | "dds"; throws Error(usage)
Overflow parse_overflow(std::string_view nick);  // "drop-oldest" | "block"; throws Error(usage)
std::string_view nick(Backend b) noexcept;
std::string_view nick(Overflow o) noexcept;

/// One end of an edge.
struct PortConfig {
  std::string topic;                          // [A-Za-z0-9_], 1..31 characters
  Backend backend = Backend::iox;
  std::uint32_t depth = 16;                   // subscriber queue / DDS KEEP_LAST history, 1..256
  Overflow overflow = Overflow::drop_oldest;
  std::uint32_t history = 0;                  // last messages a late subscriber still gets, 0..16
};

/// What a port has counted since it was created; reported in StageStats.
struct PortCounters {
  std::string topic;
  std::string_view type_name;
  bool input = false;
  bool shared_memory = false;  // really rides shared memory (asked of the transport, not assumed)
  bool loaned = false;         // and lends chunks: zero copy
  std::uint64_t messages = 0;  // published, or taken and accepted
  std::uint64_t dropped = 0;   // output: loans refused / writes failed; input: messages refused
  std::uint64_t version_mismatch = 0;
  SeqTracker seq;              // input: gaps and out-of-order messages
};

struct TypeInfo {
  std::string_view name;
  std::size_t size;
  std::size_t align;
  const dds_topic_descriptor_t* dds;
};
template <msg::Topic T> constexpr TypeInfo type_info() {
  return {msg::TypeTraits<T>::name, sizeof(T), alignof(T), msg::TypeTraits<T>::descriptor()};
}

namespace detail {

// One backend's port; implemented in iox_port.cpp and dds_port.cpp.
class PublisherPort {
 public:
  virtual ~PublisherPort() = default;
  virtual void* loan() noexcept = 0;                  // nullptr: no chunk available now
  virtual bool publish(void* sample) noexcept = 0;    // takes the loan over, published or not
  virtual void release(void* sample) noexcept = 0;    // gives an unpublished loan back
  virtual bool has_subscribers() noexcept = 0;        // some subscriber is connected now
};
class SubscriberPort {
 public:
  virtual ~SubscriberPort() = default;
  virtual const void* take() noexcept = 0;            // nullptr: nothing queued
  virtual void release(const void* sample) noexcept = 0;
  virtual bool lost_messages() noexcept = 0;          // the queue overflowed since last asked
};

// The typed-independent half of a publisher, at a stable address so loans can point at it.
struct PublisherCore {
  std::unique_ptr<PublisherPort> port;
  std::shared_ptr<PortCounters> counters;
  std::uint64_t next_seq = 0;
  std::uint16_t stage_id = 0;
  LatencyHistogram* compute = nullptr;  // where this stage's compute time is recorded, if anywhere
  bool commit(msg::Header& hdr, void* sample) noexcept;
};
struct SubscriberCore {
  std::unique_ptr<SubscriberPort> port;
  std::shared_ptr<PortCounters> counters;
  const void* take() noexcept;  // the next message whose header is acceptable
};

}  // namespace detail

template <msg::Topic T> class Loan {
 public:
  Loan() = default;
  Loan(Loan&& o) noexcept : core_(o.core_), sample_(o.sample_) { o.sample_ = nullptr; }
  Loan& operator=(Loan&& o) noexcept {
    if (this != &o) {
      reset();
      core_ = o.core_;
      sample_ = o.sample_;
      o.sample_ = nullptr;
    }
    return *this;
  }
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;
  ~Loan() { reset(); }

  explicit operator bool() const noexcept { return sample_ != nullptr; }
  T* operator->() const noexcept { return sample_; }
  T& operator*() const noexcept { return *sample_; }

  /// Hands the sample to the transport; false if the transport refused it (counted as dropped).
  bool publish() && noexcept {
    T* s = sample_;
    sample_ = nullptr;
    return s != nullptr && core_->commit(s->hdr, s);
  }

 private:
  template <msg::Topic> friend class Publisher;
  Loan(detail::PublisherCore* core, T* sample) noexcept : core_(core), sample_(sample) {}
  void reset() noexcept {
    if (sample_ != nullptr) core_->port->release(sample_);
    sample_ = nullptr;
  }
  detail::PublisherCore* core_ = nullptr;
  T* sample_ = nullptr;
};

template <msg::Topic T> class Received {
 public:
  Received() = default;
  Received(Received&& o) noexcept : core_(o.core_), sample_(o.sample_) { o.sample_ = nullptr; }
  Received& operator=(Received&& o) noexcept {
    if (this != &o) {
      reset();
      core_ = o.core_;
      sample_ = o.sample_;
      o.sample_ = nullptr;
    }
    return *this;
  }
  Received(const Received&) = delete;
  Received& operator=(const Received&) = delete;
  ~Received() { reset(); }

  explicit operator bool() const noexcept { return sample_ != nullptr; }
  const T* operator->() const noexcept { return sample_; }
  const T& operator*() const noexcept { return *sample_; }
  /// When take() returned it (CLOCK_MONOTONIC ns): the t_in of whatever this input causes.
  std::int64_t t_taken_ns() const noexcept { return t_taken_ns_; }

 private:
  template <msg::Topic> friend class Subscriber;
  Received(detail::SubscriberCore* core, const T* sample, std::int64_t t) noexcept
      : core_(core), sample_(sample), t_taken_ns_(t) {}
  void reset() noexcept {
    if (sample_ != nullptr) core_->port->release(sample_);
    sample_ = nullptr;
  }
  detail::SubscriberCore* core_ = nullptr;
  const T* sample_ = nullptr;
  std::int64_t t_taken_ns_ = 0;
};

template <msg::Topic T> class Publisher {
 public:
  Publisher() = default;
  explicit Publisher(std::unique_ptr<detail::PublisherCore> core) : core_(std::move(core)) {}

  /// A chunk to fill in place. Empty if the pool has none free right now (counted as dropped).
  /// Its contents are whatever the pool held: write every field the reader uses.
  Loan<T> loan() noexcept {
    void* p = core_->port->loan();
    if (p == nullptr) {
      ++core_->counters->dropped;
      return {};
    }
    return Loan<T>(core_.get(), static_cast<T*>(p));
  }
  const PortCounters& counters() const noexcept { return *core_->counters; }
  /// Whether a subscriber is connected now. Connections form asynchronously (RouDi's discovery
  /// loop, DDS discovery): a source waits for this before its first message, or loses it.
  bool has_subscribers() const noexcept { return core_->port->has_subscribers(); }

 private:
  std::unique_ptr<detail::PublisherCore> core_;
};

template <msg::Topic T> class Subscriber {
 public:
  Subscriber() = default;
  explicit Subscriber(std::unique_ptr<detail::SubscriberCore> core) : core_(std::move(core)) {}

  /// The next accepted message, or an empty Received when none is queued. Not accepted, counted
  /// in counters().dropped: another schema version (also version_mismatch) and a seq already
  /// taken on its stream (a duplicate, also seq.out_of_order()).
  Received<T> take() noexcept;
  /// Counts a message taken but refused by the stage for its content (a NaN sample, a shape it
  /// cannot use) with the transport's refusals: dropped, in StageStats too.
  void refuse() noexcept { ++core_->counters->dropped; }
  const PortCounters& counters() const noexcept { return *core_->counters; }

 private:
  std::unique_ptr<detail::SubscriberCore> core_;
};

/// One process's connection to both transports, and the one place it waits for input.
class Transport {
 public:
  struct Options {
    std::string runtime_name;      // unique per process (a duplicate iceoryx name aborts)
    bool iox = true;               // false: no RouDi, DDS over the network only
    std::uint32_t dds_domain = 0;
    double roudi_wait_s = 10.0;    // how long to wait for RouDi before giving up
  };
  /// Connects to RouDi (if opts.iox). Throws Error(Exit::unavailable) with what to do if RouDi
  /// does not answer within roudi_wait_s, instead of blocking for ever as iceoryx would.
  explicit Transport(Options opts);
  ~Transport();
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  /// Throws Error(Exit::config) if T is larger than the shared-memory pools (an oversized loan
  /// would abort the process), Error(Exit::usage) for a configuration the backend cannot honour.
  /// compute: where to record the stage's compute time (t_out - t_in of its trace entry).
  template <msg::Topic T>
  Publisher<T> publisher(const PortConfig& cfg, std::uint16_t stage_id = 0, LatencyHistogram* compute = nullptr) {
    auto core = std::make_unique<detail::PublisherCore>();
    core->counters = make_counters(cfg, type_info<T>(), false);
    core->port = make_publisher(type_info<T>(), cfg, *core->counters);
    core->stage_id = stage_id;
    core->compute = compute;
    return Publisher<T>(std::move(core));
  }
  template <msg::Topic T> Subscriber<T> subscriber(const PortConfig& cfg) {
    auto core = std::make_unique<detail::SubscriberCore>();
    core->counters = make_counters(cfg, type_info<T>(), true);
    core->port = make_subscriber(type_info<T>(), cfg, *core->counters);
    return Subscriber<T>(std::move(core));
  }

  /// Blocks until some subscriber may have data, wake() was called, or timeout_ns passed.
  /// Never a busy poll: iceoryx WaitSet, or a DDS waitset when the process has no iceoryx.
  void wait(std::int64_t timeout_ns);
  /// Ends a wait() early. Thread-safe.
  void wake() noexcept;
  /// Makes iceoryx publishers blocked on a slow consumer (overflow=block) return, for a stop
  /// that must not wait for that consumer. Thread-safe; the iceoryx runtime is unusable after.
  void unblock() noexcept;

  /// Every port created so far, for StageStats.
  const std::vector<std::shared_ptr<PortCounters>>& ports() const noexcept { return ports_; }
  bool has_iox() const noexcept;
  /// True if the RouDi this process registered with no longer answers, or another one replaced
  /// it. iceoryx 2.0 cannot reconnect: data between processes that registered with the dead one
  /// may still flow over the orphaned segments, but no new connection forms and a new RouDi's
  /// clients never meet ours. Three system calls; ask about once a second, not per message.
  bool roudi_lost() const noexcept;

  struct Impl;

 private:
  std::shared_ptr<PortCounters> make_counters(const PortConfig& cfg, const TypeInfo& t, bool input);
  std::unique_ptr<detail::PublisherPort> make_publisher(const TypeInfo& t, const PortConfig& cfg, PortCounters& c);
  std::unique_ptr<detail::SubscriberPort> make_subscriber(const TypeInfo& t, const PortConfig& cfg, PortCounters& c);

  std::unique_ptr<Impl> impl_;
  std::vector<std::shared_ptr<PortCounters>> ports_;
};

template <msg::Topic T> Received<T> Subscriber<T>::take() noexcept {
  const void* p = core_->take();
  if (p == nullptr) return {};
  return Received<T>(core_.get(), static_cast<const T*>(p), now_ns());
}

}  // namespace myoflow::runtime
