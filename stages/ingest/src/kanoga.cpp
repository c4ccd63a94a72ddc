#include "myoflow/ingest/kanoga.hpp"

#include <algorithm>
#include <charconv>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "list_source.hpp"
#include "myoflow/runtime/error.hpp"
#include "text_table.hpp"

namespace myoflow::ingest {

namespace fs = std::filesystem;

namespace {
constexpr std::string_view layout_hint = "the Kanoga layout is <root>/sub<S>/day<D>/D<D>M<M>T<T>.csv";
}

Recording read_kanoga_file(const std::string& path, std::uint32_t day, std::uint32_t trial, std::uint32_t motion) {
  detail::TextTableSpec spec;
  spec.columns = kanoga_channels;
  spec.hint = "a Kanoga file holds 8 comma-separated decimal numbers per line; restore the file from the dataset "
              "or leave it out of the selection (day=, trials=, motions=)";
  const detail::TextTable t = detail::read_text_table(path, spec);
  Recording r;
  r.origin = path;
  r.session_id = day;
  r.recording_id = kanoga_recording_id(day, trial, motion);
  r.n_channels = kanoga_channels;
  r.sample_rate_hz = kanoga_rate_hz;
  r.samples.resize(t.values.size());
  for (std::size_t i = 0; i < t.values.size(); ++i) r.samples[i] = static_cast<float>(t.values[i]);
  r.labels.assign(t.n_rows, static_cast<std::int32_t>(motion) - 1);
  return r;
}

std::unique_ptr<Source> open_kanoga(const std::string& root, const KanogaSelection& sel) {
  if (sel.trials.empty() || sel.motions.empty())
    throw Error(Exit::usage, "kanoga: trials= and motions= each need an item");
  for (auto m : sel.motions)
    if (m < 1 || m > 99) throw Error(Exit::usage, "kanoga: motion {} is outside 1..99 (the subset has 1..8)", m);
  for (auto t : sel.trials)
    if (t < 1 || t > 9) throw Error(Exit::usage, "kanoga: trial {} is outside 1..9 (the dataset has 1..4)", t);
  detail::require_folder(root, "Kanoga dataset root folder", "give the folder that holds sub<S>/");
  const fs::path subject = fs::path(root) / fmt::format("sub{}", sel.subject);
  detail::require_folder(subject.string(), "Kanoga subject folder",
                         fmt::format("check subject= ({}) and the root; {}", sel.subject, layout_hint));

  std::vector<std::uint32_t> days = sel.days;
  if (days.empty()) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(subject, ec)) {
      const std::string name = e.path().filename().string();
      std::uint32_t d = 0;
      if (!e.is_directory() || !name.starts_with("day")) continue;
      const auto [end, dec] = std::from_chars(name.data() + 3, name.data() + name.size(), d);
      if (dec == std::errc{} && end == name.data() + name.size() && name.size() > 3) days.push_back(d);
    }
    if (ec) throw Error(Exit::data, "{}: cannot list the folder: {}", subject.string(), ec.message());
    if (days.empty()) throw Error(Exit::data, "{}: holds no day<D> folder; {}", subject.string(), layout_hint);
    std::sort(days.begin(), days.end());
  }

  struct Item {
    std::uint32_t day, trial, motion;
    std::string path;
  };
  std::vector<Item> items;
  for (auto d : days) {
    const fs::path dir = subject / fmt::format("day{}", d);
    detail::require_folder(dir.string(), "Kanoga day folder", fmt::format("check day=; {}", layout_hint));
    for (auto t : sel.trials)
      for (auto m : sel.motions) {
        const fs::path f = dir / fmt::format("D{}M{}T{}.csv", d, m, t);
        detail::require_file(f.string(), "Kanoga file",
                             fmt::format("the subset has motions 1..8 and trials 1..4; {}", layout_hint));
        items.push_back({d, t, m, f.string()});
      }
  }
  detail::apply_order(
      items, sel.order, sel.seed, [](const Item& i) { return std::pair{i.day, i.trial}; },
      [](const Item& i) { return i.day; });

  std::vector<detail::ListSource::Loader> loaders;
  for (auto& i : items) loaders.emplace_back([i] { return read_kanoga_file(i.path, i.day, i.trial, i.motion); });
  SourceInfo info;
  info.description = fmt::format("kanoga subject {} days {} under {}, {} order", sel.subject, fmt::join(days, ","),
                                 root, nick(sel.order));
  info.n_channels = kanoga_channels;
  info.sample_rate_hz = kanoga_rate_hz;
  return std::make_unique<detail::ListSource>(std::move(info), std::move(loaders));
}

}  // namespace myoflow::ingest
