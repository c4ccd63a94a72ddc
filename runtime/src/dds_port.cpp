// The Cyclone DDS backend (C API, 0.10.2) with the same generated types as iceoryx.
// QoS: RELIABLE, KEEP_LAST(depth), VOLATILE — the combination that stays on shared memory
// (KEEP_ALL, deadlines, manual liveliness or ignore-local silently fall back to the network).
// Loans when dds_is_loan_available says so; otherwise preallocated samples that dds_write copies.

#include <dds/ddsc/dds_loan_api.h>

#include <chrono>
#include <thread>
#include <vector>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/roudi_config.hpp"
#include "transport_impl.hpp"

namespace myoflow::runtime {
namespace {

dds_qos_t* edge_qos(const PortConfig& cfg) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, static_cast<int32_t>(cfg.depth));
  // History for late joiners is TRANSIENT_LOCAL, which stays on shared memory up to depth 16.
  dds_qset_durability(q, cfg.history > 0 ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  if (cfg.history > 0)
    dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, static_cast<int32_t>(cfg.history), DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return q;
}

dds_entity_t check(dds_entity_t rc, const PortConfig& cfg, const char* what) {
  if (rc < 0) throw Error(Exit::unavailable, "topic '{}': {} failed: {}", cfg.topic, what, dds_strretcode(-rc));
  return rc;
}

void report_shm(const Transport::Impl& t, const PortConfig& cfg, const TypeInfo& type, const char* role,
                PortCounters& c) {
  if (c.shared_memory)
    log::info("dds {} '{}' ({}): shared memory engaged, loans {}", role, cfg.topic, type.name,
              c.loaned ? "available" : "NOT available (copying)");
  else if (t.dds_shm_configured)
    log::warn("dds {} '{}' ({}): shared memory is configured but did NOT engage: this port falls back to the "
              "network (check QoS and that RouDi runs)",
              role, cfg.topic, type.name);
  else
    log::info("dds {} '{}' ({}): network transport (shared memory not configured)", role, cfg.topic, type.name);
}

class DdsPublisher final : public detail::PublisherPort {
 public:
  DdsPublisher(Transport::Impl& t, const TypeInfo& type, const PortConfig& cfg, PortCounters& c) : topic_name_(cfg.topic) {
    const dds_entity_t pp = t.dds_participant();
    topic_ = check(dds_create_topic(pp, type.dds, cfg.topic.c_str(), nullptr, nullptr), cfg, "dds_create_topic");
    dds_qos_t* q = edge_qos(cfg);
    writer_ = dds_create_writer(pp, topic_, q, nullptr);
    dds_delete_qos(q);
    check(writer_, cfg, "dds_create_writer");
    c.shared_memory = dds_is_shared_memory_available(writer_);
    c.loaned = dds_is_loan_available(writer_);
    shared_memory_ = c.shared_memory;
    loaned_ = c.loaned;
    if (!loaned_) {
      for (int i = 0; i < 4; ++i) {
        heap_.emplace_back(new std::byte[type.size]());
        free_.push_back(heap_.back().get());
      }
    }
    report_shm(t, cfg, type, "writer", c);
  }
  ~DdsPublisher() override {
    drain();
    dds_delete(writer_);
  }

  void* loan() noexcept override {
    if (loaned_) {
      void* p = nullptr;
      const dds_return_t rc = dds_loan_sample(writer_, &p);
      if (rc != DDS_RETCODE_OK) {
        if (refusals_++ == 0) log::warn("topic '{}': dds_loan_sample failed: {}", topic_name_, dds_strretcode(-rc));
        return nullptr;
      }
      return p;
    }
    if (free_.empty()) return nullptr;
    void* p = free_.back();
    free_.pop_back();
    return p;
  }
  bool publish(void* sample) noexcept override {
    const dds_return_t rc = dds_write(writer_, sample);  // a loaned sample now belongs to the writer
    last_write_ns_ = now_ns();
    if (!loaned_) free_.push_back(sample);
    if (rc != DDS_RETCODE_OK && errors_++ == 0)
      log::warn("topic '{}': dds_write failed: {}", topic_name_, dds_strretcode(-rc));
    return rc == DDS_RETCODE_OK;
  }
  void release(void* sample) noexcept override {
    if (loaned_)
      dds_return_loan(writer_, &sample, 1);
    else
      free_.push_back(sample);
  }
  bool has_subscribers() noexcept override {
    if (matched_readers() == 0) {
      matched_since_ns_ = 0;
      return false;
    }
    if (!shared_memory_) return true;
    // Over shared memory Cyclone hands each sample to an iceoryx publisher, and RouDi connects the
    // reader's iceoryx subscriber to it in its discovery loop (every 100 ms), which can come after
    // DDS discovery has matched the two. A sample written in between reaches no one and no counter
    // sees it (under ASan one of 300 went so). A match counts once it has held for three loops.
    const std::int64_t now = now_ns();
    if (matched_since_ns_ == 0) matched_since_ns_ = now;
    return now - matched_since_ns_ >= shm_settle_ns;
  }

 private:
  // Over shared memory a reader's Cyclone moves each sample from its iceoryx queue on a listener
  // thread, and drops any sample whose writer it no longer knows. Deleting the writer tells the
  // readers over the network, which can beat a busy listener thread: the last samples written,
  // end of stream among them, then vanish with no counter seeing it (1 of 50 did in CI under
  // load). Cyclone's own linger on delete waits for acknowledgements only, and counts
  // shared-memory readers as having acknowledged at once; so the writer stays until its readers
  // have gone, as they do after end of stream, or until shm_drain_ns has passed since its last
  // write (docs/transport.md).
  void drain() noexcept {
    if (!shared_memory_ || last_write_ns_ == 0) return;
    while (now_ns() - last_write_ns_ < shm_drain_ns && matched_readers() > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }

  std::uint32_t matched_readers() noexcept {
    dds_publication_matched_status_t st{};
    return dds_get_publication_matched_status(writer_, &st) == DDS_RETCODE_OK ? st.current_count : 0;
  }

  std::string topic_name_;
  static constexpr std::int64_t shm_settle_ns = 300'000'000;
  static constexpr std::int64_t shm_drain_ns = 1'000'000'000;
  dds_entity_t topic_ = 0, writer_ = 0;
  bool loaned_ = false, shared_memory_ = false;
  std::int64_t matched_since_ns_ = 0;  // when the current match was first seen; 0: none
  std::int64_t last_write_ns_ = 0;     // 0: nothing written yet
  std::vector<std::unique_ptr<std::byte[]>> heap_;  // samples dds_write copies from, when no loans
  std::vector<void*> free_;
  std::uint64_t refusals_ = 0, errors_ = 0;
};

void on_data_available(dds_entity_t /*reader*/, void* arg) {
  iox_user_trigger_trigger(static_cast<iox_user_trigger_t>(arg));
}

class DdsSubscriber final : public detail::SubscriberPort {
 public:
  DdsSubscriber(Transport::Impl& t, const TypeInfo& type, const PortConfig& cfg, PortCounters& c) : impl_(t) {
    const dds_entity_t pp = t.dds_participant();
    topic_ = check(dds_create_topic(pp, type.dds, cfg.topic.c_str(), nullptr, nullptr), cfg, "dds_create_topic");
    dds_qos_t* q = edge_qos(cfg);
    dds_listener_t* l = nullptr;
    // With iceoryx in the process, the one wait is the iceoryx WaitSet: a DDS arrival pokes its trigger.
    if (t.iox) {
      l = dds_create_listener(t.trigger);
      dds_lset_data_available(l, on_data_available);
    }
    reader_ = dds_create_reader(pp, topic_, q, l);
    dds_delete_qos(q);
    if (l != nullptr) dds_delete_listener(l);
    check(reader_, cfg, "dds_create_reader");
    if (!t.iox) {
      cond_ = check(dds_create_readcondition(reader_, DDS_ANY_STATE), cfg, "dds_create_readcondition");
      check(dds_waitset_attach(t.dds_ws, cond_, reader_), cfg, "dds_waitset_attach");
    }
    c.shared_memory = dds_is_shared_memory_available(reader_);
    c.loaned = dds_is_loan_available(reader_);
    report_shm(t, cfg, type, "reader", c);
  }
  ~DdsSubscriber() override {
    if (cond_ > 0) dds_waitset_detach(impl_.dds_ws, cond_);
    dds_delete(reader_);  // deletes its read condition
  }

  const void* take() noexcept override {
    for (;;) {
      void* buf[1] = {nullptr};
      dds_sample_info_t info[1];
      const dds_return_t n = dds_take(reader_, buf, info, 1, 1);  // buf[0] = nullptr: lend us the sample
      if (n <= 0) return nullptr;
      if (info[0].valid_data) return buf[0];
      dds_return_loan(reader_, buf, n);  // a dispose/unregister notice, no data
    }
  }
  void release(const void* sample) noexcept override {
    void* buf[1] = {const_cast<void*>(sample)};
    dds_return_loan(reader_, buf, 1);
  }
  // KEEP_LAST replaces old samples without a status to ask; gaps show in the seq numbers only.
  bool lost_messages() noexcept override { return false; }

 private:
  Transport::Impl& impl_;
  dds_entity_t topic_ = 0, reader_ = 0, cond_ = 0;
};

}  // namespace

std::unique_ptr<detail::PublisherPort> make_dds_publisher(Transport::Impl& t, const TypeInfo& type,
                                                          const PortConfig& cfg, PortCounters& c) {
  if (cfg.overflow == Overflow::block)
    throw Error(Exit::usage,
                "topic '{}': overflow=block is not possible over dds (Cyclone has no backpressure on shared memory, "
                "and KEEP_ALL leaves it); use transport iox for a blocking edge",
                cfg.topic);
  t.dds_participant();
  if (t.dds_shm_configured) check_fits_pools(type, cfg, type.size + cyclone_shm_overhead_bytes, "DDS writer");
  return std::make_unique<DdsPublisher>(t, type, cfg, c);
}

std::unique_ptr<detail::SubscriberPort> make_dds_subscriber(Transport::Impl& t, const TypeInfo& type,
                                                            const PortConfig& cfg, PortCounters& c) {
  if (cfg.overflow == Overflow::block)
    throw Error(Exit::usage, "topic '{}': overflow=block is not possible over dds; use transport iox", cfg.topic);
  return std::make_unique<DdsSubscriber>(t, type, cfg, c);
}

}  // namespace myoflow::runtime
