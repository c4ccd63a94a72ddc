// The iceoryx backend: publishers and subscribers over the iceoryx 2.0.3 C binding.
// Service triple: ("myoflow", <topic>, <type name>).


#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "transport_impl.hpp"

namespace myoflow::runtime {
namespace {

constexpr const char* service = "myoflow";

class IoxPublisher final : public detail::PublisherPort {
 public:
  IoxPublisher(const TypeInfo& type, const PortConfig& cfg, const std::string& node)
      : size_(static_cast<std::uint32_t>(type.size)), align_(static_cast<std::uint32_t>(type.align)), topic_(cfg.topic) {
    iox_pub_options_t o;
    iox_pub_options_init(&o);
    o.historyCapacity = cfg.history;
    o.nodeName = node.c_str();
    o.subscriberTooSlowPolicy = cfg.overflow == Overflow::block ? ConsumerTooSlowPolicy_WAIT_FOR_CONSUMER
                                                                : ConsumerTooSlowPolicy_DISCARD_OLDEST_DATA;
    const std::string event(type.name);
    pub_ = iox_pub_init(&storage_, service, cfg.topic.c_str(), event.c_str(), &o);
  }
  ~IoxPublisher() override { iox_pub_deinit(pub_); }

  void* loan() noexcept override {
    void* p = nullptr;
    const auto r = iox_pub_loan_aligned_chunk(pub_, &p, size_, align_);
    if (r != AllocationResult_SUCCESS) {
      if (refusals_++ == 0)
        log::warn("topic '{}': iceoryx refused a loan (result {}); counting drops from here",
                  topic_, static_cast<int>(r));
      return nullptr;
    }
    return p;
  }
  bool publish(void* sample) noexcept override {
    iox_pub_publish_chunk(pub_, sample);  // hands the chunk over, delivered or not
    return true;
  }
  void release(void* sample) noexcept override { iox_pub_release_chunk(pub_, sample); }
  bool has_subscribers() noexcept override { return iox_pub_has_subscribers(pub_); }

 private:
  iox_pub_storage_t storage_{};
  iox_pub_t pub_ = nullptr;
  std::uint32_t size_, align_;
  std::string topic_;
  std::uint64_t refusals_ = 0;
};

class IoxSubscriber final : public detail::SubscriberPort {
 public:
  IoxSubscriber(Transport::Impl& t, const TypeInfo& type, const PortConfig& cfg, const std::string& node)
      : ws_(t.ws), topic_(cfg.topic) {
    iox_sub_options_t o;
    iox_sub_options_init(&o);
    o.queueCapacity = cfg.depth;
    o.historyRequest = std::min(cfg.history, cfg.depth);
    o.nodeName = node.c_str();
    o.queueFullPolicy = cfg.overflow == Overflow::block ? QueueFullPolicy_BLOCK_PRODUCER
                                                        : QueueFullPolicy_DISCARD_OLDEST_DATA;
    const std::string event(type.name);
    sub_ = iox_sub_init(&storage_, service, cfg.topic.c_str(), event.c_str(), &o);
    if (iox_ws_attach_subscriber_state(ws_, sub_, SubscriberState_HAS_DATA, 0, nullptr) != WaitSetResult_SUCCESS)
      throw Error(Exit::software, "topic '{}': cannot attach the subscriber to the WaitSet (full?)", cfg.topic);
  }
  ~IoxSubscriber() override {
    iox_ws_detach_subscriber_state(ws_, sub_, SubscriberState_HAS_DATA);
    iox_sub_deinit(sub_);
  }

  const void* take() noexcept override {
    const void* p = nullptr;
    const auto r = iox_sub_take_chunk(sub_, &p);
    if (r == ChunkReceiveResult_SUCCESS) return p;
    if (r != ChunkReceiveResult_NO_CHUNK_AVAILABLE && errors_++ == 0)
      log::error("topic '{}': iceoryx take failed (result {}): too many chunks held?", topic_, static_cast<int>(r));
    return nullptr;
  }
  void release(const void* sample) noexcept override { iox_sub_release_chunk(sub_, sample); }
  bool lost_messages() noexcept override { return iox_sub_has_lost_chunks(sub_); }

 private:
  iox_sub_storage_t storage_{};
  iox_sub_t sub_ = nullptr;
  iox_ws_t ws_;
  std::string topic_;
  std::uint64_t errors_ = 0;
};

}  // namespace

std::unique_ptr<detail::PublisherPort> make_iox_publisher(Transport::Impl& t, const TypeInfo& type,
                                                          const PortConfig& cfg, PortCounters& c) {
  check_fits_pools(type, cfg, type.size, "publisher");
  c.shared_memory = true;
  c.loaned = true;
  return std::make_unique<IoxPublisher>(type, cfg, t.opts.runtime_name);
}

std::unique_ptr<detail::SubscriberPort> make_iox_subscriber(Transport::Impl& t, const TypeInfo& type,
                                                            const PortConfig& cfg, PortCounters& c) {
  c.shared_memory = true;
  c.loaned = true;
  return std::make_unique<IoxSubscriber>(t, type, cfg, t.opts.runtime_name);
}

}  // namespace myoflow::runtime
