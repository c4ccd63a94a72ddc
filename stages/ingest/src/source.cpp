// open_source(): the URI of each scheme turned into its typed selection (the keys are listed in
// source.hpp and docs/ingest.md; keep the three in step).

#include "myoflow/ingest/source.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "myoflow/ingest/bundle.hpp"
#include "myoflow/ingest/dataset_3dc.hpp"
#include "myoflow/ingest/generic.hpp"
#include "myoflow/ingest/kanoga.hpp"
#include "myoflow/ingest/longterm3dc.hpp"
#include "myoflow/ingest/rec.hpp"
#include "myoflow/ingest/synthetic.hpp"
#include "myoflow/ingest/uri.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::ingest {

namespace {

// The query of one URI, read key by key; unknown keys are refused up front.
class Query {
 public:
  Query(const Uri& uri, std::vector<std::string_view> known) : uri_(uri) {
    for (const auto& [k, v] : uri.params)
      if (std::find(known.begin(), known.end(), k) == known.end())
        throw Error(Exit::usage, "source '{}': key '{}' is not known for {}:; known keys: {}", uri.text, k, uri.scheme,
                    fmt::join(known, ", "));
  }
  const std::string* get(std::string_view key) const { return uri_.find(key); }

  std::string str(std::string_view key, std::string_view def) const {
    const auto* v = get(key);
    return v ? *v : std::string(def);
  }
  std::int64_t integer(std::string_view key, std::int64_t def, std::int64_t lo, std::int64_t hi) const {
    const auto* v = get(key);
    if (!v) return def;
    std::int64_t x = 0;
    const auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), x);
    if (v->empty() || ec != std::errc{} || end != v->data() + v->size() || x < lo || x > hi)
      throw Error(Exit::usage, "source '{}': {}={} is not an integer in {}..{}", uri_.text, key, *v, lo, hi);
    return x;
  }
  std::uint32_t u32(std::string_view key, std::uint32_t def) const {
    return static_cast<std::uint32_t>(integer(key, def, 0, std::numeric_limits<std::uint32_t>::max()));
  }
  std::uint32_t required_u32(std::string_view key, std::string_view what) const {
    if (!get(key)) throw Error(Exit::usage, "source '{}': {}= is required ({})", uri_.text, key, what);
    return u32(key, 0);
  }
  double real(std::string_view key, double def) const {
    const auto* v = get(key);
    if (!v) return def;
    double x = 0;
    const auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), x);
    if (v->empty() || ec != std::errc{} || end != v->data() + v->size() || !std::isfinite(x))
      throw Error(Exit::usage, "source '{}': {}={} is not a finite number", uri_.text, key, *v);
    return x;
  }
  std::vector<std::uint32_t> list(std::string_view key, std::vector<std::uint32_t> def) const {
    const auto* v = get(key);
    if (!v) return def;
    std::vector<std::uint32_t> out;
    for (auto x : parse_index_list(*v, fmt::format("source '{}': {}", uri_.text, key))) {
      if (x < 0 || x > std::numeric_limits<std::uint32_t>::max())
        throw Error(Exit::usage, "source '{}': {}: {} is negative or too large", uri_.text, key, x);
      out.push_back(static_cast<std::uint32_t>(x));
    }
    return out;
  }
  std::vector<std::string> words(std::string_view key, std::vector<std::string> def) const {
    const auto* v = get(key);
    if (!v) return def;
    std::vector<std::string> out;
    std::string_view rest(*v);
    while (true) {
      const auto comma = rest.find(',');
      out.emplace_back(rest.substr(0, comma));
      if (comma == std::string_view::npos) break;
      rest = rest.substr(comma + 1);
    }
    for (std::size_t i = 0; i < out.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (out[i] == out[j]) throw Error(Exit::usage, "source '{}': {}: '{}' appears twice", uri_.text, key, out[i]);
    return out;
  }
  Order order() const { return parse_order(str("order", "protocol")); }
  std::uint64_t seed() const {
    return static_cast<std::uint64_t>(integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
  }
  /// The dataset has a fixed format: channels= and rate_hz=, if given, must agree with it.
  void expect(std::string_view dataset, std::uint32_t channels, double rate_hz) const {
    if (get("channels") && u32("channels", 0) != channels)
      throw Error(Exit::data, "source '{}': channels={} contradicts the {} data, which has {} channels; correct or "
                  "drop channels=", uri_.text, *get("channels"), dataset, channels);
    if (get("rate_hz") && real("rate_hz", 0) != rate_hz)
      throw Error(Exit::data, "source '{}': rate_hz={} contradicts the {} data, sampled at {} Hz; correct or drop "
                  "rate_hz=", uri_.text, *get("rate_hz"), dataset, rate_hz);
  }
  void require_path(std::string_view what) const {
    if (uri_.path.empty())
      throw Error(Exit::usage, "source '{}': give the {} after '{}:'", uri_.text, what, uri_.scheme);
  }

 private:
  const Uri& uri_;
};

std::int32_t label_value(const Query& q) {
  return static_cast<std::int32_t>(q.integer("label", -1, -1, std::numeric_limits<std::int32_t>::max()));
}

std::unique_ptr<Source> single(Recording r, std::string description) {
  struct One final : Source {
    SourceInfo info_;
    std::optional<Recording> rec_;
    const SourceInfo& info() const noexcept override { return info_; }
    std::optional<Recording> next() override {
      std::optional<Recording> out = std::move(rec_);
      rec_.reset();
      return out;
    }
  };
  auto s = std::make_unique<One>();
  s->info_ = {std::move(description), r.n_channels, r.sample_rate_hz, 1};
  s->rec_ = std::move(r);
  return s;
}

std::unique_ptr<Source> open_csv(const Uri& u) {
  const Query q(u, {"rate_hz", "channels", "label_column", "label", "skip_rows", "delimiter", "session", "recording"});
  q.require_path("CSV file");
  CsvOptions o;
  if (!q.get("rate_hz")) throw Error(Exit::usage, "source '{}': rate_hz= is required (the sample rate in Hz)", u.text);
  o.sample_rate_hz = q.real("rate_hz", 0);
  if (q.get("channels")) o.n_channels = q.u32("channels", 0);
  if (const auto* lc = q.get("label_column")) {
    if (*lc == "last") o.label_column_last = true;
    else o.label_column = q.u32("label_column", 0);
  }
  o.label = label_value(q);
  if (q.get("label") && q.get("label_column"))
    throw Error(Exit::usage, "source '{}': give label= (one label for the file) or label_column=, not both", u.text);
  o.skip_rows = q.u32("skip_rows", 0);
  const std::string d = q.str("delimiter", ",");
  if (d == "," || d == "comma") o.delimiter = ',';
  else if (d == ";" || d == "semicolon") o.delimiter = ';';
  else if (d == "tab" || d == "\t") o.delimiter = '\t';
  else if (d == "space" || d == " ") o.delimiter = ' ';
  else throw Error(Exit::usage, "source '{}': delimiter={} is not one of , ; tab space", u.text, d);
  o.session_id = q.u32("session", 0);
  o.recording_id = q.u32("recording", 0);
  Recording r = read_csv_recording(u.path, o);
  return single(std::move(r), fmt::format("csv {}", u.path));
}

std::unique_ptr<Source> open_npy(const Uri& u) {
  const Query q(u, {"rate_hz", "channels", "layout", "labels", "label", "session", "recording"});
  q.require_path(".npy file");
  NpyOptions o;
  if (!q.get("rate_hz")) throw Error(Exit::usage, "source '{}': rate_hz= is required (the sample rate in Hz)", u.text);
  o.sample_rate_hz = q.real("rate_hz", 0);
  if (q.get("channels")) o.n_channels = q.u32("channels", 0);
  const std::string layout = q.str("layout", "sample-major");
  if (layout != "sample-major" && layout != "channel-major")
    throw Error(Exit::usage, "source '{}': layout={} is not sample-major or channel-major", u.text, layout);
  o.channel_major = layout == "channel-major";
  o.labels_path = q.str("labels", "");
  o.label = label_value(q);
  if (q.get("label") && q.get("labels"))
    throw Error(Exit::usage, "source '{}': give label= (one label for the file) or labels=, not both", u.text);
  o.session_id = q.u32("session", 0);
  o.recording_id = q.u32("recording", 0);
  Recording r = read_npy_recording(u.path, o);
  return single(std::move(r), fmt::format("npy {}", u.path));
}

std::unique_ptr<Source> open_3dc_uri(const Uri& u) {
  const Query q(u, {"participant", "split", "cycles", "gestures", "order", "seed", "channels", "rate_hz"});
  q.require_path("dataset root folder");
  q.expect("3DC", three_dc_channels, three_dc_rate_hz);
  ThreeDcSelection s;
  s.participant = q.required_u32("participant", "which Participant<N> folder, e.g. participant=1");
  s.splits = q.words("split", s.splits);
  s.cycles = q.list("cycles", s.cycles);
  s.gestures = q.list("gestures", s.gestures);
  s.order = q.order();
  s.seed = q.seed();
  return open_3dc(u.path, s);
}

std::unique_ptr<Source> open_longterm_uri(const Uri& u) {
  const Query q(u, {"participant", "session", "cycles", "gestures", "order", "seed", "channels", "rate_hz"});
  q.require_path("dataset root folder");
  q.expect("Long-term 3DC", three_dc_channels, three_dc_rate_hz);
  LongTermSelection s;
  s.participant = q.required_u32("participant", "which Participant<P> folder, e.g. participant=0");
  for (const auto& w : q.words("session", {})) s.sessions.push_back(parse_longterm_session(w));
  s.cycles = q.list("cycles", s.cycles);
  s.gestures = q.list("gestures", s.gestures);
  s.order = q.order();
  s.seed = q.seed();
  return open_longterm3dc(u.path, s);
}

std::unique_ptr<Source> open_kanoga_uri(const Uri& u) {
  const Query q(u, {"subject", "day", "trials", "motions", "order", "seed", "channels", "rate_hz"});
  q.require_path("dataset root folder");
  q.expect("Kanoga", kanoga_channels, kanoga_rate_hz);
  KanogaSelection s;
  s.subject = q.required_u32("subject", "which sub<S> folder, e.g. subject=1");
  s.days = q.list("day", {});
  s.trials = q.list("trials", s.trials);
  s.motions = q.list("motions", s.motions);
  s.order = q.order();
  s.seed = q.seed();
  return open_kanoga(u.path, s);
}

std::unique_ptr<Source> open_bundled_uri(const Uri& u) {
  const Query q(u, {"split", "cycles", "gestures", "order", "seed", "channels", "rate_hz"});
  BundleSelection s;
  if (q.get("split")) s.splits = q.words("split", {});
  if (q.get("cycles")) s.cycles = q.list("cycles", {});
  if (q.get("gestures")) s.gestures = q.list("gestures", {});
  s.order = q.order();
  s.seed = q.seed();
  auto src = open_bundled(u.path.empty() ? default_bundle_path() : u.path, s);
  q.expect("bundled", src->info().n_channels, src->info().sample_rate_hz);
  return src;
}

std::unique_ptr<Source> open_rec_uri(const Uri& u) {
  const Query q(u, {"topic", "damaged", "channels", "rate_hz"});
  q.require_path("recording (a .myorec segment or its folder)");
  RecSelection s;
  s.topic = q.str("topic", "");
  const std::string damaged = q.str("damaged", "refuse");
  if (damaged != "refuse" && damaged != "skip")
    throw Error(Exit::usage, "source '{}': damaged={} is not refuse or skip", u.text, damaged);
  s.skip_damaged = damaged == "skip";
  auto src = open_rec(u.path, s);
  q.expect("recorded", src->info().n_channels, src->info().sample_rate_hz);
  return src;
}

std::unique_ptr<Source> open_synthetic_uri(const Uri& u) {
  const Query q(u, {"channels", "rate_hz", "gestures", "gesture_s", "transition_s", "amplitude", "shift", "drift",
                    "order", "seed", "day", "days", "duration_s"});
  if (!u.path.empty())
    throw Error(Exit::usage, "source '{}': synthetic: takes no path; write synthetic:?channels=10&...", u.text);
  SyntheticSourceConfig c;
  SyntheticConfig& g = c.generator;
  g.n_channels = q.u32("channels", g.n_channels);
  g.sample_rate_hz = q.real("rate_hz", g.sample_rate_hz);
  g.n_gestures = q.u32("gestures", g.n_gestures);
  g.gesture_s = q.real("gesture_s", g.gesture_s);
  g.transition_s = q.real("transition_s", g.transition_s);
  g.amplitude = q.real("amplitude", g.amplitude);
  g.shift_channels = q.real("shift", g.shift_channels);
  g.drift = q.real("drift", g.drift);
  const std::string order = q.str("order", "protocol");
  if (order != "protocol" && order != "shuffled")
    throw Error(Exit::usage, "source '{}': order={} is not protocol or shuffled for synthetic:", u.text, order);
  g.shuffled = order == "shuffled";
  g.seed = q.seed();
  g.day = q.u32("day", 0);
  c.days = q.u32("days", 1);
  c.duration_s = q.real("duration_s", 0.0);
  return open_synthetic(c);
}

}  // namespace

std::string_view nick(Order order) noexcept {
  switch (order) {
    case Order::protocol: return "protocol";
    case Order::shuffled: return "shuffled";
    case Order::shuffled_all: return "shuffled-all";
  }
  return "?";
}

Order parse_order(std::string_view n) {
  for (Order o : {Order::protocol, Order::shuffled, Order::shuffled_all})
    if (nick(o) == n) return o;
  throw Error(Exit::usage, "order={} is not one of protocol (the dataset's order), shuffled (the gestures of each "
              "cycle or trial in a seeded random order), shuffled-all (all recordings of each session)", n);
}

std::unique_ptr<Source> open_source(std::string_view text) {
  const Uri u = parse_uri(text);
  if (u.scheme == "3dc") return open_3dc_uri(u);
  if (u.scheme == "longterm3dc") return open_longterm_uri(u);
  if (u.scheme == "kanoga") return open_kanoga_uri(u);
  if (u.scheme == "csv") return open_csv(u);
  if (u.scheme == "npy") return open_npy(u);
  if (u.scheme == "bundled") return open_bundled_uri(u);
  if (u.scheme == "synthetic") return open_synthetic_uri(u);
  if (u.scheme == "rec") return open_rec_uri(u);
  throw Error(Exit::usage, "source '{}': scheme '{}' is not known; known: 3dc, longterm3dc, kanoga, csv, npy, bundled, "
              "synthetic, rec (docs/ingest.md)", text, u.scheme);
}

std::vector<Recording> read_all(Source& source) {
  std::vector<Recording> out;
  while (auto r = source.next()) out.push_back(std::move(*r));
  return out;
}

}  // namespace myoflow::ingest
