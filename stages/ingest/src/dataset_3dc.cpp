#include "myoflow/ingest/dataset_3dc.hpp"

#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "list_source.hpp"
#include "myoflow/runtime/error.hpp"
#include "text_table.hpp"

namespace myoflow::ingest {

namespace fs = std::filesystem;

Recording read_3dc_file(const std::string& path, std::uint32_t session_id, std::uint32_t recording_id,
                        std::int32_t label) {
  detail::TextTableSpec spec;
  spec.columns = three_dc_channels;
  spec.integers = true;
  spec.hint = "a 3DC EMG file holds 10 comma-separated integers per line; restore the file from the dataset "
              "or leave it out of the selection (cycles=, gestures=)";
  detail::TextTable t = detail::read_text_table(path, spec);
  Recording r;
  r.origin = path;
  r.session_id = session_id;
  r.recording_id = recording_id;
  r.n_channels = three_dc_channels;
  r.sample_rate_hz = three_dc_rate_hz;
  r.samples.resize(t.values.size());
  for (std::size_t i = 0; i < t.values.size(); ++i) r.samples[i] = static_cast<float>(t.values[i]);  // exact: |v| <= 2^24
  r.labels.assign(t.n_rows, label);
  return r;
}

std::unique_ptr<Source> open_3dc(const std::string& root, const ThreeDcSelection& sel) {
  if (sel.splits.empty() || sel.cycles.empty() || sel.gestures.empty())
    throw Error(Exit::usage, "3dc: the selection is empty (split=, cycles= and gestures= each need an item)");
  for (const auto& s : sel.splits)
    if (s != "train" && s != "test") throw Error(Exit::usage, "3dc: split '{}' is neither train nor test", s);
  for (auto g : sel.gestures)
    if (g >= three_dc_gestures) throw Error(Exit::usage, "3dc: gesture {} is outside 0..10", g);
  for (auto c : sel.cycles)
    if (c > 9) throw Error(Exit::usage, "3dc: cycle {} is outside 0..9 (the dataset has 0..3)", c);

  const std::string layout_hint =
      "the 3DC layout is <root>/Participant<N>/{train,test}/EMG/3dc_EMG_gesture_<cycle>_<gesture>.txt";
  detail::require_folder(root, "3DC dataset root folder", "give the folder that holds Participant<N>/");
  const fs::path participant = fs::path(root) / fmt::format("Participant{}", sel.participant);
  detail::require_folder(participant.string(), "3DC participant folder",
                         fmt::format("check participant= ({}) and the root; {}", sel.participant, layout_hint));

  struct Item {
    std::uint32_t session_id, cycle, gesture;
    std::string path;
  };
  std::vector<Item> items;
  for (const auto& split : sel.splits) {
    const std::uint32_t sid = split == "train" ? 0 : 1;
    const fs::path emg = participant / split / "EMG";
    detail::require_folder(emg.string(), "3DC split folder", layout_hint);
    for (auto c : sel.cycles)
      for (auto g : sel.gestures) {
        const fs::path f = emg / fmt::format("3dc_EMG_gesture_{}_{}.txt", c, g);
        detail::require_file(f.string(), "3DC EMG file",
                             fmt::format("the dataset has cycles 0..3 and gestures 0..10; {}", layout_hint));
        items.push_back({sid, c, g, f.string()});
      }
  }
  detail::apply_order(
      items, sel.order, sel.seed, [](const Item& i) { return std::pair{i.session_id, i.cycle}; },
      [](const Item& i) { return i.session_id; });

  std::vector<detail::ListSource::Loader> loaders;
  loaders.reserve(items.size());
  for (auto& i : items)
    loaders.emplace_back([i] {
      return read_3dc_file(i.path, i.session_id, three_dc_recording_id(i.session_id, i.cycle, i.gesture),
                           static_cast<std::int32_t>(i.gesture));
    });
  SourceInfo info;
  info.description = fmt::format("3dc participant {} ({}) under {}, {} order", sel.participant,
                                 fmt::join(sel.splits, ", "), root, nick(sel.order));
  info.n_channels = three_dc_channels;
  info.sample_rate_hz = three_dc_rate_hz;
  return std::make_unique<detail::ListSource>(std::move(info), std::move(loaders));
}

}  // namespace myoflow::ingest
