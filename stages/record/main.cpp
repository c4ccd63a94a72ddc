// myoflow-record: writes the messages of up to 7 topics, of any topic types, to a folder of
// checksummed, append-only recording segments (docs/record.md). A recording of SampleBlocks
// replays through myoflow-ingest (source=rec:<folder>); every recording is read by
// `myoflow record info` and exported to .npy or CSV by `myoflow record export`.
//
//   myoflow-record in0=raw dir=recordings/today
//   myoflow-record in0=raw in1=features in1.type=FeatureFrame in2=predictions in2.type=Prediction
//                  dir=rec fsync=every:1 rotate_mb=64 rotate_s=600    (one command line)
//
// Each message is written as it is taken, one write(2) each; fsync= says when it is made durable.
// A message that cannot be written (disk full) is counted and logged, and recording goes on.
// The node stops when every input has delivered its end of stream (stop_at_end=true), or on
// SIGINT/SIGTERM; either way it writes the index and trailer and syncs before exiting.

#include <unistd.h>

#include <ctime>
#include <functional>
#include <memory>

#include "myoflow/record/sample_pack.hpp"
#include "myoflow/record/stage_params.hpp"
#include "myoflow/record/writer.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::int64_t realtime_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Input {
  std::string topic;
  std::function<std::size_t(record::Writer&)> drain;  // takes and writes what is queued; returns how many
  std::function<std::uint64_t()> gaps;
  std::uint64_t dropped = 0;  // taken but not written
  bool ended = false;
};

void run(Node& node) {
  const Params& p = node.params();
  const auto sp = record::stage_params();
  std::vector<record::StreamSpec> streams;
  std::vector<std::pair<std::string, std::string>> ports;  // port, type
  for (int i = 0; i < record::max_inputs; ++i) {
    const std::string port = fmt::format("in{}", i);
    if (p.str(port).empty()) continue;
    const std::string& type = p.str(port + ".type");
    msg::for_each_topic_type([&]<class T>() {  // the type is one of these: its spec's choices
      if (type == msg::TypeTraits<T>::name)
        streams.push_back({p.str(port), type, static_cast<std::uint32_t>(sizeof(T)), msg::schema_version});
    });
    for (const auto& s : streams)
      if (&s != &streams.back() && s.topic == p.str(port))
        throw Error(Exit::usage, "{}={}: that topic is recorded twice", port, p.str(port));
    ports.emplace_back(port, type);
  }
  if (streams.empty()) throw Error(Exit::usage, "nothing to record: give in0=<topic> (and in0.type=, in1=, ...)");

  record::WriterConfig cfg;
  cfg.dir = p.str("dir");
  cfg.name = p.str("file_name");
  cfg.fsync = record::parse_fsync(p.str("fsync"));
  const double mb = p.real("rotate_mb");
  cfg.rotate_bytes = record::mebibytes(mb, "rotate_mb");
  cfg.rotate_s = p.real("rotate_s");
  cfg.index_every = p.integer("index_every");
  cfg.text = record::recording_description(node.params(), node.name(), node.stage_id(), sp);
  record::Writer writer(cfg, streams);

  // One typed drain per input, resolved here once.
  std::vector<Input> inputs(ports.size());
  for (std::uint32_t i = 0; i < ports.size(); ++i) {
    Input& in = inputs[i];
    in.topic = streams[i].topic;
    msg::for_each_topic_type([&]<class T>() {
      if (ports[i].second != msg::TypeTraits<T>::name) return;
      auto sub = std::make_shared<Subscriber<T>>(node.subscriber<T>(ports[i].first));
      in.gaps = [sub] { return sub->counters().seq.gaps(); };
      auto scratch = std::make_shared<std::vector<unsigned char>>(sizeof(T));  // a packed SampleBlock
      in.drain = [sub, i, &in, scratch](record::Writer& w) -> std::size_t {
        std::size_t n = 0;
        while (auto m = sub->take()) {
          ++n;
          try {
            if constexpr (std::is_same_v<T, msg::SampleBlock>) {
              const std::size_t packed = record::pack_sample_block(*m, scratch->data());
              w.append(i, scratch->data(), static_cast<std::uint32_t>(packed), realtime_ns(), m.t_taken_ns(),
                       record::flag_packed_rows);
            } else {
              w.append(i, &*m, record::recorded_bytes(*m), realtime_ns(), m.t_taken_ns());
            }
          } catch (const Error& e) {
            ++in.dropped;
            if ((in.dropped & (in.dropped - 1)) == 0)  // the 1st, 2nd, 4th, ...: loud but bounded
              log::error("'{}': message seq {} not recorded ({} so far): {}", in.topic, m->hdr.seq, in.dropped, e.what());
          }
          if (msg::is_end_of_stream(m->hdr)) in.ended = true;
        }
        return n;
      };
    });
  }
  const bool stop_at_end = p.flag("stop_at_end");
  log::info("recording {} topic(s) to {} (fsync {}, rotate at {} MiB / {} s)", inputs.size(), writer.path(),
            record::format_fsync(cfg.fsync), mb, cfg.rotate_s);
  node.ready();

  while (node.running()) {
    node.wait();
    for (std::uint32_t i = 0; i < inputs.size(); ++i) {
      inputs[i].drain(writer);
      writer.set_losses(i, inputs[i].gaps(), inputs[i].dropped);
    }
    try {
      writer.tick(now_ns());
    } catch (const Error& e) {
      log::error("{}", e.what());
    }
    if (stop_at_end && std::all_of(inputs.begin(), inputs.end(), [](const Input& in) { return in.ended; })) {
      log::info("end of stream on every input");
      node.stop();
    }
  }
  for (std::uint32_t i = 0; i < inputs.size(); ++i) {  // what arrived while stopping
    inputs[i].drain(writer);
    writer.set_losses(i, inputs[i].gaps(), inputs[i].dropped);
  }
  writer.close();
  const auto& st = writer.stats();
  std::uint64_t gaps = 0, dropped = 0;
  for (const auto& in : inputs) {
    gaps += in.gaps();
    dropped += in.dropped;
  }
  log::info("recorded {} messages ({} bytes) in {} segment(s), last {}; {} syncs (slowest {:.2f} ms); {} input gaps, "
            "{} not written", st.messages, st.bytes, st.segments, writer.path(), st.syncs,
            static_cast<double>(st.max_sync_ns) / 1e6, gaps, dropped);
  fmt::print("{}: recorded {} messages in {} segment(s) under {}; {} input gaps, {} not written\n", node.name(),
             st.messages, st.segments, cfg.dir, gaps, dropped);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-record", "Records any set of topics to checksummed, append-only segments.",
                   record::stage_params(), run);
}
