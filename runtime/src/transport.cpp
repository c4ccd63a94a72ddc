#include "myoflow/runtime/transport.hpp"


#include <cctype>
#include <cstring>
#include <thread>

#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/roudi.hpp"
#include "myoflow/runtime/roudi_config.hpp"
#include "myoflow/runtime/trace.hpp"
#include "transport_impl.hpp"

namespace myoflow::runtime {

Backend parse_backend(std::string_view n) {
  if (n == "iox") return Backend::iox;
  if (n == "dds") return Backend::dds;
  throw Error(Exit::usage, "transport '{}' is not one of iox, dds", n);
}
Overflow parse_overflow(std::string_view n) {
  if (n == "drop-oldest") return Overflow::drop_oldest;
  if (n == "block") return Overflow::block;
  throw Error(Exit::usage, "overflow policy '{}' is not one of drop-oldest, block", n);
}
std::string_view nick(Backend b) noexcept { return b == Backend::iox ? "iox" : "dds"; }
std::string_view nick(Overflow o) noexcept { return o == Overflow::block ? "block" : "drop-oldest"; }

void check_fits_pools(const TypeInfo& type, const PortConfig& cfg, std::uint64_t bytes, const char* what) {
  const std::uint64_t max = max_chunk_payload_bytes();
  if (bytes > max)
    throw Error(Exit::config,
                "{} '{}' of {}: a {} sample needs a {}-byte shared-memory chunk, larger than RouDi's largest "
                "({} bytes); an oversized loan would abort the process. Start RouDi with pools from "
                "`myoflow roudi-config` (or set MYOFLOW_IOX_MAX_CHUNK_BYTES to match the RouDi in use)",
                what, cfg.topic, nick(cfg.backend), type.name, bytes, max);
}

// ---- the backend-independent halves of publishers and subscribers ------------------------

bool detail::PublisherCore::commit(msg::Header& hdr, void* sample) noexcept {
  hdr.schema_version = msg::schema_version;
  hdr.seq = next_seq++;
  const std::int64_t t = now_ns();
  const std::int64_t compute_time = finish_trace(hdr, stage_id, t);
  if (compute != nullptr && compute_time >= 0) compute->record(compute_time);
  if (!port->publish(sample)) {
    ++counters->dropped;
    return false;
  }
  ++counters->messages;
  return true;
}

const void* detail::SubscriberCore::take() noexcept {
  for (;;) {
    const void* p = port->take();
    if (p == nullptr) return nullptr;
    const auto* h = static_cast<const msg::Header*>(p);
    if (h->schema_version != msg::schema_version) {
      // A writer built from other schemas: its bytes mean something else. Refuse, say so once.
      if (counters->version_mismatch++ == 0)
        log::error("topic '{}' ({}): refusing messages of schema version {}; this build reads version {}. "
                   "Rebuild the writer (or this reader) from the same schemas/",
                   counters->topic, counters->type_name, h->schema_version, msg::schema_version);
      ++counters->dropped;
      port->release(p);
      continue;
    }
    // A stream's first message says nothing about loss, unless the transport knows its queue
    // overflowed: then everything before it, from seq 0, was dropped here.
    const auto r = counters->seq.observe(h->stream_id, h->seq);
    if (r.first && h->seq > 0 && port->lost_messages()) counters->seq.add_missing(h->seq);
    if (r.restarted)  // rare: a publisher was killed and started again
      log::warn("topic '{}': stream {} starts again at seq 0, its publisher restarted: counted as a gap ({} restart(s))",
                counters->topic, h->stream_id, counters->seq.restarts());
    if (r.out_of_order) {
      // A seq already taken (a duplicating writer or link): its data went through once already,
      // twice would count its windows twice. Refuse it; say so once per input.
      if (counters->seq.out_of_order() == 1)
        log::error("topic '{}': stream {} repeats seq {} (a duplicate): refused, and counted from here on", counters->topic,
                   h->stream_id, h->seq);
      ++counters->dropped;
      port->release(p);
      continue;
    }
    ++counters->messages;
    return p;
  }
}

// ---- Transport ----------------------------------------------------------------------------

Transport::Transport(Options opts) : impl_(std::make_unique<Impl>()) {
  impl_->opts = std::move(opts);
  if (!impl_->opts.iox) return;
  // iox_runtime_init would wait for ever for a missing RouDi; ask first, and give up with advice.
  const std::int64_t deadline = now_ns() + static_cast<std::int64_t>(impl_->opts.roudi_wait_s * 1e9);
  bool warned = false;
  while (!roudi_running()) {
    if (roudi_denied())
      throw Error(Exit::unavailable,
                  "RouDi runs, but this user may not reach it (permission denied on /tmp/roudi): its graphs are limited "
                  "to a group (settings.shm_group) this process is not in. Add the user to that group (usermod -aG "
                  "<group> <user>, then log in again) or run as a member");
    if (now_ns() >= deadline)
      throw Error(Exit::unavailable,
                  "RouDi (the iceoryx daemon) is not running (no answer on /tmp/roudi after {} s). Start the graph "
                  "with `myoflow launch`, or start RouDi yourself: iox-roudi -c deploy/roudi.toml",
                  impl_->opts.roudi_wait_s);
    if (!warned) log::info("waiting up to {} s for RouDi", impl_->opts.roudi_wait_s);
    warned = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  impl_->roudi_id = roudi_identity();
  iox_set_loglevel(Iceoryx_LogLevel_Warn);  // before init; iceoryx's default also prints debug lines
  if (impl_->opts.runtime_name.empty() || impl_->opts.runtime_name.size() > 100)
    throw Error(Exit::usage, "iceoryx runtime name '{}' must have 1..100 characters", impl_->opts.runtime_name);
  iox_runtime_init(impl_->opts.runtime_name.c_str());
  impl_->iox = true;
  impl_->ws = iox_ws_init(&impl_->ws_storage);
  impl_->trigger = iox_user_trigger_init(&impl_->trigger_storage);
  if (iox_ws_attach_user_trigger_event(impl_->ws, impl_->trigger, 0, nullptr) != WaitSetResult_SUCCESS)
    throw Error(Exit::software, "cannot attach the wake-up trigger to the iceoryx WaitSet");
}

Transport::~Transport() {
  // Ports are gone by now (they are declared after the Transport that made them).
  if (impl_->participant > 0) dds_delete(impl_->participant);  // deletes readers, writers, waitset
  if (impl_->iox) {
    iox_ws_detach_user_trigger_event(impl_->ws, impl_->trigger);
    iox_user_trigger_deinit(impl_->trigger);
    iox_ws_deinit(impl_->ws);
    // No iox_runtime_shutdown() here: in 2.0.3 it races the keep-alive thread, which can then
    // wait for ever at exit for RouDi's answer about an app RouDi already forgot (seen here).
    // The runtime unregisters from RouDi in its own destructor at exit.
  }
}

bool Transport::has_iox() const noexcept { return impl_->iox; }

bool Transport::roudi_lost() const noexcept { return impl_->iox && roudi_identity() != impl_->roudi_id; }

dds_entity_t Transport::Impl::dds_participant() {
  std::call_once(dds_once, [this] {
    dds_shm_configured = ensure_dds_config(iox ? DdsConfig::shm : DdsConfig::udp);
    if (dds_shm_configured && !iox)
      throw Error(Exit::usage,
                  "the Cyclone DDS configuration in effect (CYCLONEDDS_URI) enables shared memory, but this node "
                  "runs without iceoryx (iox=false): use a configuration without <SharedMemory> (deploy/cyclonedds-udp.xml)");
    if (iox && !dds_shm_configured)
      log::warn("the Cyclone DDS configuration in effect (CYCLONEDDS_URI) has no shared memory: this node's dds "
                "edges go over UDP on loopback instead; unset CYCLONEDDS_URI, or use deploy/cyclonedds-shm.xml, "
                "for shared memory");
    participant = dds_create_participant(static_cast<dds_domainid_t>(opts.dds_domain), nullptr, nullptr);
    if (participant < 0)
      throw Error(Exit::unavailable, "cannot create a DDS participant in domain {}: {}", opts.dds_domain,
                  dds_strretcode(-participant));
    if (!iox) {
      dds_ws = dds_create_waitset(participant);
      dds_guard = dds_create_guardcondition(participant);
      if (dds_ws < 0 || dds_guard < 0 || dds_waitset_attach(dds_ws, dds_guard, 0) < 0)
        throw Error(Exit::software, "cannot set up the DDS waitset");
    }
  });
  if (participant <= 0) throw Error(Exit::unavailable, "the DDS participant could not be created earlier");
  return participant;
}

std::shared_ptr<PortCounters> Transport::make_counters(const PortConfig& cfg, const TypeInfo& t, bool input) {
  if (cfg.topic.empty() || cfg.topic.size() >= sizeof(msg::StagePortStats{}.topic))
    throw Error(Exit::usage, "topic name '{}' must have 1 to 31 characters", cfg.topic);
  for (char ch : cfg.topic)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'))
      throw Error(Exit::usage, "topic name '{}' may hold only letters, digits and '_'", cfg.topic);
  if (cfg.depth < 1 || cfg.depth > 256)
    throw Error(Exit::usage, "topic '{}': depth {} is outside 1..256", cfg.topic, cfg.depth);
  if (cfg.history > 16)
    throw Error(Exit::usage, "topic '{}': history {} is above 16 (iceoryx's limit, and shared memory's for DDS)",
                cfg.topic, cfg.history);
  auto c = std::make_shared<PortCounters>();
  c->topic = cfg.topic;
  c->type_name = t.name;
  c->input = input;
  ports_.push_back(c);
  return c;
}

std::unique_ptr<detail::PublisherPort> Transport::make_publisher(const TypeInfo& t, const PortConfig& cfg,
                                                                 PortCounters& c) {
  if (cfg.backend == Backend::iox) {
    if (!impl_->iox)
      throw Error(Exit::usage, "topic '{}' uses transport iox, but this node runs without iceoryx", cfg.topic);
    if (cfg.overflow == Overflow::block) ++impl_->blocking_publishers;
    return make_iox_publisher(*impl_, t, cfg, c);
  }
  return make_dds_publisher(*impl_, t, cfg, c);
}

std::unique_ptr<detail::SubscriberPort> Transport::make_subscriber(const TypeInfo& t, const PortConfig& cfg,
                                                                   PortCounters& c) {
  if (cfg.backend == Backend::iox) {
    if (!impl_->iox)
      throw Error(Exit::usage, "topic '{}' uses transport iox, but this node runs without iceoryx", cfg.topic);
    return make_iox_subscriber(*impl_, t, cfg, c);
  }
  return make_dds_subscriber(*impl_, t, cfg, c);
}

void Transport::wait(std::int64_t timeout_ns) {
  if (timeout_ns < 0) timeout_ns = 0;
  if (impl_->iox) {
    timespec ts{static_cast<time_t>(timeout_ns / 1'000'000'000), static_cast<long>(timeout_ns % 1'000'000'000)};
    iox_notification_info_t infos[64];
    uint64_t missed = 0;
    iox_ws_timed_wait(impl_->ws, ts, infos, 64, &missed);
    return;
  }
  if (impl_->dds_ws > 0) {
    dds_attach_t xs[64];
    dds_waitset_wait(impl_->dds_ws, xs, 64, timeout_ns);
    bool triggered = false;
    dds_take_guardcondition(impl_->dds_guard, &triggered);  // re-arm the wake-up
    return;
  }
  // No iceoryx and no DDS input (a pure network-side source): wait on a condition variable.
  std::unique_lock lock(impl_->idle_mutex);
  impl_->idle_cv.wait_for(lock, std::chrono::nanoseconds(timeout_ns), [this] { return impl_->idle_woken; });
  impl_->idle_woken = false;
}

void Transport::unblock() noexcept {
  // Releases a publisher waiting in WAIT_FOR_CONSUMER for a consumer that will not come.
  if (impl_->iox && impl_->blocking_publishers > 0) iox_runtime_shutdown();
}

void Transport::wake() noexcept {
  if (impl_->iox) iox_user_trigger_trigger(impl_->trigger);
  if (impl_->dds_guard > 0) dds_set_guardcondition(impl_->dds_guard, true);
  {
    std::lock_guard lock(impl_->idle_mutex);
    impl_->idle_woken = true;
  }
  impl_->idle_cv.notify_all();
}

}  // namespace myoflow::runtime
