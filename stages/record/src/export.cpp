// Export of a recording to .npy or CSV (export.hpp).

#include "myoflow/record/export.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "myoflow/record/segments.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::record {
namespace {

// The fields of one message, in column order, and its array data (if any).
struct Row {
  std::vector<std::pair<const char*, std::int64_t>> ints;
  std::vector<std::pair<const char*, double>> reals;
  std::string group;            // output group within the topic (a FeatureFrame's set), "" = the topic
  const float* data = nullptr;  // one row of the data array
  std::size_t n_data = 0;
  const char* data_name = "";   // npy: <data_name>.npy; csv: <data_prefix><k> columns
  const char* data_prefix = "";
};

void common(Row& r, const msg::Header& h, std::int64_t recorded) {
  r.ints = {{"seq", static_cast<std::int64_t>(h.seq)},
            {"stream_id", h.stream_id},
            {"session_id", h.session_id},
            {"recording_id", h.recording_id},
            {"label", h.label},
            {"flags", h.flags},
            {"source_time_ns", h.source_time_ns},
            {"recorded_unix_ns", recorded}};
}

template <class T> void fields(Row& r, const T& m);
template <> void fields(Row& r, const msg::SampleBlock& m) {
  r.ints.insert(r.ints.end(), {{"n_channels", m.n_channels}, {"n_samples", m.n_samples},
                               {"first_sample_index", static_cast<std::int64_t>(m.first_sample_index)}});
  r.reals.push_back({"sample_rate_hz", m.sample_rate_hz});
}
template <> void fields(Row& r, const msg::FeatureFrame& m) {
  r.ints.insert(r.ints.end(), {{"window_index", static_cast<std::int64_t>(m.window_index)},
                               {"recording_window", static_cast<std::int64_t>(m.recording_window)},
                               {"first_sample", static_cast<std::int64_t>(m.first_sample)},
                               {"window_samples", m.window_samples},
                               {"undefined_values", m.undefined_values},
                               {"feature_set", m.feature_set},
                               {"n_values", m.n_values}});
  r.reals.push_back({"sample_rate_hz", m.sample_rate_hz});
  r.group = fmt::format("set{}", m.feature_set);
  r.data = m.values;
  r.n_data = std::min(m.n_values, msg::max_feature_values);
  r.data_name = "values";
  r.data_prefix = "v";
}
template <> void fields(Row& r, const msg::Prediction& m) {
  r.ints.insert(r.ints.end(), {{"window_index", static_cast<std::int64_t>(m.window_index)},
                               {"model_version", static_cast<std::int64_t>(m.model_version)},
                               {"gesture", m.gesture},
                               {"n_classes", m.n_classes}});
  r.data = m.probabilities;
  r.n_data = std::min(m.n_classes, msg::max_classes);
  r.data_name = "probabilities";
  r.data_prefix = "p";
}
template <> void fields(Row& r, const msg::LabelSpan& m) {
  r.ints.insert(r.ints.end(), {{"first_window", static_cast<std::int64_t>(m.first_window)},
                               {"last_window", static_cast<std::int64_t>(m.last_window)},
                               {"gesture", m.gesture},
                               {"kind", m.kind},
                               {"model_version", static_cast<std::int64_t>(m.model_version)}});
}
template <> void fields(Row& r, const msg::ModelUpdate& m) {
  r.ints.insert(r.ints.end(), {{"version", static_cast<std::int64_t>(m.version)},
                               {"architecture", m.architecture},
                               {"byte_length", m.byte_length},
                               {"crc32", m.crc32}});
}
template <> void fields(Row& r, const msg::StageStats& m) {
  r.ints.insert(r.ints.end(), {{"stage_id", m.stage_id},
                               {"pid", m.pid},
                               {"uptime_ns", m.uptime_ns},
                               {"state", m.state},
                               {"n_ports", m.n_ports},
                               {"compute_count", static_cast<std::int64_t>(m.compute_count)},
                               {"compute_p50_ns", m.compute_p50_ns},
                               {"compute_p99_ns", m.compute_p99_ns},
                               {"compute_max_ns", m.compute_max_ns},
                               {"cpu_ns", m.cpu_ns}});
}
template <class T> void fields(Row&, const T&) {}  // the benchmark payloads: their headers only

// One output group (a topic, or one feature set of it): columns gathered for npy, or a CSV
// written as rows come.
struct Group {
  std::string base;  // <out>/<topic>[-<group>]
  std::vector<std::string> int_names, real_names;
  std::vector<std::vector<std::int64_t>> ints;
  std::vector<std::vector<double>> reals;
  std::vector<float> data;
  std::size_t n_data = 0, rows = 0;
  std::string data_name;
  std::ofstream csv;
};

class Exporter {
 public:
  Exporter(std::string out, ExportFormat f, ExportReport& report) : out_(std::move(out)), format_(f), report_(report) {}

  template <msg::Topic T> void add(const std::string& topic, const T& m, std::int64_t recorded) {
    Row r;
    common(r, m.hdr, recorded);
    fields(r, m);
    Group& g = group(topic, r);
    if constexpr (std::is_same_v<T, msg::SampleBlock>) return add_samples(topic, g, r, m);
    if (g.rows > 0 && r.n_data != g.n_data)
      throw Error(Exit::data, "recording: topic '{}'{}: {} changes from {} to {} at seq {}; export cannot make one "
                  "array of it", topic, r.group.empty() ? "" : " " + r.group, r.data_name, g.n_data, r.n_data, m.hdr.seq);
    g.n_data = r.n_data;
    if constexpr (std::is_same_v<T, msg::ModelUpdate>) write_model(topic, m);
    if (format_ == ExportFormat::csv) {
      if (g.rows == 0) csv_header(g, r, r.n_data);
      std::string line;
      for (const auto& [k, v] : r.ints) line += fmt::format("{},", v);
      for (const auto& [k, v] : r.reals) line += fmt::format("{},", v);
      for (std::size_t i = 0; i < r.n_data; ++i) line += fmt::format("{},", r.data[i]);
      line.back() = '\n';
      g.csv << line;
    } else {
      keep(g, r);
      g.data.insert(g.data.end(), r.data, r.data + r.n_data);
    }
    ++g.rows;
  }

  void finish() {
    for (auto& [key, g] : groups_) {
      if (format_ == ExportFormat::csv) {
        g.csv.close();
        if (!g.csv) throw Error(Exit::unavailable, "export: writing {}.csv failed", g.base);
        report_.files.push_back(g.base + ".csv");
        continue;
      }
      std::filesystem::create_directories(g.base);
      for (std::size_t i = 0; i < g.int_names.size(); ++i) npy(g.base + "/" + g.int_names[i] + ".npy", {g.rows}, g.ints[i].data());
      for (std::size_t i = 0; i < g.real_names.size(); ++i) npy(g.base + "/" + g.real_names[i] + ".npy", {g.rows}, g.reals[i].data());
      if (g.data_name == "samples") {
        npy(g.base + "/samples.npy", {labels_[key].size(), g.n_data}, g.data.data());
        npy(g.base + "/sample_labels.npy", {labels_[key].size()}, labels_[key].data());
      } else if (!g.data_name.empty()) {
        npy(g.base + "/" + g.data_name + ".npy", {g.rows, g.n_data}, g.data.data());
      }
    }
  }

 private:
  Group& group(const std::string& topic, const Row& r) {
    const std::string key = r.group.empty() ? topic : topic + "-" + r.group;
    auto [it, fresh] = groups_.try_emplace(key);
    Group& g = it->second;
    if (fresh) {
      g.base = out_ + "/" + key;
      for (const auto& [k, v] : r.ints) g.int_names.emplace_back(k);
      for (const auto& [k, v] : r.reals) g.real_names.emplace_back(k);
      g.ints.resize(g.int_names.size());
      g.reals.resize(g.real_names.size());
      g.data_name = r.data_name;
      if (format_ == ExportFormat::csv) {
        g.csv.open(g.base + ".csv");
        if (!g.csv) throw Error(Exit::unavailable, "export: cannot create {}.csv", g.base);
      }
    }
    return g;
  }

  void keep(Group& g, const Row& r) {
    for (std::size_t i = 0; i < r.ints.size(); ++i) g.ints[i].push_back(r.ints[i].second);
    for (std::size_t i = 0; i < r.reals.size(); ++i) g.reals[i].push_back(r.reals[i].second);
  }

  void csv_header(Group& g, const Row& r, std::size_t n_data) {
    std::string line;
    for (const auto& [k, v] : r.ints) line += fmt::format("{},", k);
    for (const auto& [k, v] : r.reals) line += fmt::format("{},", k);
    for (std::size_t i = 0; i < n_data; ++i) line += fmt::format("{}{},", r.data_prefix, i);
    line.back() = '\n';
    g.csv << line;
  }

  void add_samples(const std::string& topic, Group& g, Row& r, const msg::SampleBlock& m) {
    const std::uint32_t nc = std::min(m.n_channels, msg::max_channels), ns = std::min(m.n_samples, msg::max_block_samples);
    if (g.rows > 0 && nc != channels_[topic])
      throw Error(Exit::data, "recording: topic '{}': the channel count changes from {} to {} at seq {}; export cannot "
                  "make one array of it", topic, channels_[topic], nc, m.hdr.seq);
    channels_[topic] = nc;
    g.n_data = nc;
    g.data_name = "samples";
    if (format_ == ExportFormat::csv) {
      if (g.rows == 0) {
        std::string line = "seq,session_id,recording_id,sample_index,label";
        for (std::uint32_t c = 0; c < nc; ++c) line += fmt::format(",ch{}", c);
        g.csv << line << '\n';
      }
      for (std::uint32_t s = 0; s < ns; ++s) {
        std::string line = fmt::format("{},{},{},{},{}", m.hdr.seq, m.hdr.session_id, m.hdr.recording_id,
                                       m.first_sample_index + s, m.hdr.label);
        for (std::uint32_t c = 0; c < nc; ++c) line += fmt::format(",{}", m.data[c][s]);
        g.csv << line << '\n';
      }
    } else {
      keep(g, r);
      auto& labels = labels_[topic];
      for (std::uint32_t s = 0; s < ns; ++s) {
        for (std::uint32_t c = 0; c < nc; ++c) g.data.push_back(m.data[c][s]);
        labels.push_back(m.hdr.label);
      }
    }
    ++g.rows;
  }

  void write_model(const std::string& topic, const msg::ModelUpdate& m) {
    const std::string dir = out_ + "/" + topic;
    std::filesystem::create_directories(dir);
    const std::string path = fmt::format("{}/model-v{}.myom", dir, m.version);
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(m.payload), std::min<std::uint32_t>(m.byte_length, sizeof m.payload));
    if (!f) throw Error(Exit::unavailable, "export: cannot write {}", path);
    report_.files.push_back(path);
  }

  template <class V> void npy(const std::string& path, const std::vector<std::size_t>& shape, const V* values) {
    runtime::write_npy(path, shape, values);
    report_.files.push_back(path);
  }

  std::string out_;
  ExportFormat format_;
  ExportReport& report_;
  std::map<std::string, Group> groups_;
  std::map<std::string, std::vector<std::int32_t>> labels_;
  std::map<std::string, std::uint32_t> channels_;
};

}  // namespace

ExportFormat parse_export_format(std::string_view nick) {
  if (nick == "npy") return ExportFormat::npy;
  if (nick == "csv") return ExportFormat::csv;
  throw Error(Exit::usage, "format '{}' is not npy or csv", nick);
}

ExportReport export_recording(const std::string& file_or_dir, const std::string& out_dir, ExportFormat format,
                              const std::vector<std::string>& topics) {
  ExportReport report;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw Error(Exit::unavailable, "export: cannot create {}: {}", out_dir, ec.message());
  Exporter ex(out_dir, format, report);
  for (const auto& path : resolve_segments(file_or_dir)) {
    const Segment seg = read_segment(path);
    const Scan& s = seg.scan;
    if (!s.header_ok)
      throw Error(Exit::data, "{}: the segment has no usable header{}", path,
                  s.damage.empty() ? std::string() : ": " + s.damage.front().what);
    if (s.torn) report.problems.push_back(*s.torn);
    report.problems.insert(report.problems.end(), s.damage.begin(), s.damage.end());
    report.problems.insert(report.problems.end(), s.index_problems.begin(), s.index_problems.end());
    for (const auto& m : s.messages) {
      const Stream& st = seg.stream(m);
      if (!topics.empty() && std::find(topics.begin(), topics.end(), st.topic) == topics.end()) continue;
      bool known = false;
      msg::for_each_topic_type([&]<class T>() {
        if (st.type != msg::TypeTraits<T>::name) return;
        known = true;
        if (const std::string why = decode_problem(st, st.type, sizeof(T)); !why.empty())
          throw Error(Exit::data, "{}: {}", path, why);
        auto value = std::make_unique<T>();  // ModelUpdate is 1 MiB: not on the stack
        decode(seg, m, *value);
        ex.add(st.topic, *value, m.t_ns);
      });
      if (!known) throw Error(Exit::data, "{}: stream '{}' holds type '{}', which this build does not know", path, st.topic, st.type);
      ++report.messages;
    }
  }
  ex.finish();
  return report;
}

}  // namespace myoflow::record
