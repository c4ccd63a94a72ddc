#include "myoflow/ingest/longterm3dc.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "list_source.hpp"
#include "myoflow/ingest/dataset_3dc.hpp"
#include "myoflow/runtime/error.hpp"
#include "text_table.hpp"

namespace myoflow::ingest {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view layout_hint =
    "the Long-term 3DC layout is <root>/Participant<P>/Training<T>/EMG/3dc_EMG_gesture_<cycle>_<gesture>.txt and "
    "<root>/Participant<P>/Evaluation<E>/{3dc_EMG_gesture.txt, 3dc_EMG_Timestamp_gesture.txt, timestamps.txt, "
    "gesture_asked.txt}";

bool digits(std::string_view s, std::size_t at, std::size_t n, std::int64_t& v) noexcept {
  if (at + n > s.size()) return false;
  v = 0;
  for (std::size_t i = at; i < at + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    v = v * 10 + (s[i] - '0');
  }
  return true;
}

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
std::int64_t days_from_civil(std::int64_t y, std::int64_t m, std::int64_t d) noexcept {
  y -= m <= 2 ? 1 : 0;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

std::int64_t days_in_month(std::int64_t y, std::int64_t m) noexcept {
  static constexpr std::int64_t days[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return m == 2 && leap ? 29 : days[m - 1];
}

// The non-blank lines of a text file with their line numbers; trailing blank lines are ignored,
// others refused, an empty file refused.
struct Lines {
  std::vector<std::string_view> text;
  std::vector<std::size_t> line_no;
};
Lines read_lines(const std::string& path, const std::string& content, std::string_view hint) {
  Lines out;
  std::string_view rest(content);
  std::size_t n = 0, first_blank = 0;
  while (!rest.empty()) {
    const auto nl = rest.find('\n');
    std::string_view line = rest.substr(0, nl);
    rest = nl == std::string_view::npos ? std::string_view{} : rest.substr(nl + 1);
    ++n;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
    while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
    if (line.empty()) {
      if (first_blank == 0) first_blank = n;
      continue;
    }
    if (first_blank != 0)
      throw Error(Exit::data, "{}:{}: the line is blank, but data follows on line {}; {}", path, first_blank, n, hint);
    out.text.push_back(line);
    out.line_no.push_back(n);
  }
  if (out.text.empty()) throw Error(Exit::data, "{}: no data: the file is empty; {}", path, hint);
  return out;
}

std::int64_t parse_time(const std::string& path, std::size_t line, std::string_view text, std::string_view hint) {
  std::int64_t ns = 0;
  if (!parse_iso8601_ns(text, ns))
    throw Error(Exit::data, "{}:{}: '{}' is not an ISO-8601 date-time such as 2019-06-12 14:33:21.123456; {}", path,
                line, text, hint);
  return ns;
}

}  // namespace

std::string LongTermSession::folder() const {
  return fmt::format("{}{}", kind == Kind::training ? "Training" : "Evaluation", index);
}

LongTermSession parse_longterm_session(std::string_view name) {
  std::string lower(name);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](char c) { return static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c); });
  LongTermSession s;
  std::string_view num;
  if (lower.starts_with("training")) {
    s.kind = LongTermSession::Kind::training;
    num = std::string_view(lower).substr(8);
  } else if (lower.starts_with("evaluation")) {
    s.kind = LongTermSession::Kind::evaluation;
    num = std::string_view(lower).substr(10);
  } else {
    throw Error(Exit::usage, "longterm3dc: session '{}' is not training<T> or evaluation<E>, e.g. training0", name);
  }
  const auto [end, ec] = std::from_chars(num.data(), num.data() + num.size(), s.index);
  if (num.empty() || ec != std::errc{} || end != num.data() + num.size() || s.index > 99)
    throw Error(Exit::usage, "longterm3dc: session '{}' needs a number 0..99 after its kind, e.g. evaluation2", name);
  return s;
}

bool parse_iso8601_ns(std::string_view s, std::int64_t& ns) noexcept {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  std::int64_t y = 0, mo = 0, d = 0, h = 0, mi = 0, sec = 0;
  if (!digits(s, 0, 4, y) || s.size() < 19 || s[4] != '-' || !digits(s, 5, 2, mo) || s[7] != '-' ||
      !digits(s, 8, 2, d) || (s[10] != 'T' && s[10] != ' ') || !digits(s, 11, 2, h) || s[13] != ':' ||
      !digits(s, 14, 2, mi) || s[16] != ':' || !digits(s, 17, 2, sec))
    return false;
  if (mo < 1 || mo > 12 || d < 1 || d > days_in_month(y, mo) || h > 23 || mi > 59 || sec > 59) return false;
  std::size_t i = 19;
  std::int64_t frac_ns = 0;
  if (i < s.size() && (s[i] == '.' || s[i] == ',')) {
    ++i;
    std::size_t n = 0;
    std::int64_t scale = 100'000'000;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
      if (++n > 9) return false;
      frac_ns += (s[i] - '0') * scale;
      scale /= 10;
      ++i;
    }
    if (n == 0) return false;
  }
  std::int64_t offset_s = 0;
  if (i < s.size()) {
    if (s[i] == 'Z' || s[i] == 'z') {
      ++i;
    } else if (s[i] == '+' || s[i] == '-') {
      const std::int64_t sign = s[i] == '-' ? -1 : 1;
      std::int64_t oh = 0, om = 0;
      if (!digits(s, i + 1, 2, oh)) return false;
      i += 3;
      if (i < s.size() && s[i] == ':') ++i;
      if (!digits(s, i, 2, om) || oh > 23 || om > 59) return false;
      i += 2;
      offset_s = sign * (oh * 3600 + om * 60);
    }
  }
  if (i != s.size()) return false;
  const std::int64_t secs = days_from_civil(y, mo, d) * 86'400 + h * 3600 + mi * 60 + sec - offset_s;
  ns = secs * 1'000'000'000 + frac_ns;
  return true;
}

std::vector<std::int32_t> evaluation_labels(std::span<const std::int64_t> sample_time_ns,
                                            std::span<const std::int64_t> prompt_time_ns,
                                            std::span<const std::int32_t> prompt_gesture, std::size_t window,
                                            std::size_t hop) {
  if (prompt_time_ns.size() != prompt_gesture.size())
    throw Error(Exit::software, "evaluation_labels: {} prompt times but {} prompt gestures", prompt_time_ns.size(),
                prompt_gesture.size());
  if (window == 0 || hop == 0) throw Error(Exit::software, "evaluation_labels: window and hop must be positive");
  const std::size_t n = sample_time_ns.size();
  std::vector<std::int32_t> labels(n, -1);
  std::size_t taken = 0;  // prompts the pointer has passed; 0 = before the first prompt
  for (std::size_t c = window / 2; c < n; c += hop) {
    // At most one prompt per segment, strictly earlier than the segment's stamp.
    if (taken < prompt_time_ns.size() && prompt_time_ns[taken] < sample_time_ns[c]) ++taken;
    const std::int32_t label = taken == 0 ? -1 : prompt_gesture[taken - 1];
    std::fill(labels.begin() + static_cast<std::ptrdiff_t>(c),
              labels.begin() + static_cast<std::ptrdiff_t>(std::min(c + hop, n)), label);
  }
  return labels;
}

Recording read_longterm_evaluation(const std::string& folder, std::uint32_t session_id) {
  const fs::path dir(folder);
  const std::string emg_path = (dir / "3dc_EMG_gesture.txt").string();
  const std::string ts_path = (dir / "3dc_EMG_Timestamp_gesture.txt").string();
  const std::string prompt_path = (dir / "timestamps.txt").string();
  const std::string asked_path = (dir / "gesture_asked.txt").string();
  const std::string hint = "restore the session from the dataset or leave it out with session=";

  detail::TextTableSpec spec;
  spec.columns = three_dc_channels;
  spec.hint = "an evaluation EMG file holds 10 comma-separated values per line; " + hint;
  const detail::TextTable emg = detail::read_text_table(emg_path, spec);
  const std::size_t n = emg.n_rows;

  // The logger starts before the EMG: keep the last len(EMG) timestamps.
  const std::string ts_content = detail::read_file(ts_path, "timestamp file");
  const Lines ts_lines = read_lines(ts_path, ts_content, hint);
  if (ts_lines.text.size() < n)
    throw Error(Exit::data, "{}: has {} timestamps but {} has {} samples; the samples take the last {} timestamps, "
                "so there must be at least as many; {}", ts_path, ts_lines.text.size(), emg_path, n, n, hint);
  const std::size_t skip = ts_lines.text.size() - n;
  std::vector<std::int64_t> sample_ns(n);
  for (std::size_t i = 0; i < n; ++i)
    sample_ns[i] = parse_time(ts_path, ts_lines.line_no[skip + i], ts_lines.text[skip + i], hint);

  const std::string prompt_content = detail::read_file(prompt_path, "prompt timestamp file");
  const std::string asked_content = detail::read_file(asked_path, "prompted gesture file");
  const Lines prompts = read_lines(prompt_path, prompt_content, hint);
  const Lines asked = read_lines(asked_path, asked_content, hint);
  if (prompts.text.size() != asked.text.size())
    throw Error(Exit::data, "{} has {} prompts but {} has {} gestures; the two files are read line by line in "
                "parallel and must have as many lines; {}", prompt_path, prompts.text.size(), asked_path,
                asked.text.size(), hint);
  std::vector<std::int64_t> prompt_ns(prompts.text.size());
  std::vector<std::int32_t> gesture(prompts.text.size());
  for (std::size_t i = 0; i < prompts.text.size(); ++i) {
    prompt_ns[i] = parse_time(prompt_path, prompts.line_no[i], prompts.text[i], hint);
    const std::string_view g = asked.text[i];
    double v = 0;
    const auto [end, ec] = std::from_chars(g.data(), g.data() + g.size(), v);
    if (ec != std::errc{} || end != g.data() + g.size() || !(v >= 0 && v < three_dc_gestures) || v != std::floor(v))
      throw Error(Exit::data, "{}:{}: '{}' is not a gesture index 0..10 (written like 3 or 3.0); {}", asked_path,
                  asked.line_no[i], g, hint);
    gesture[i] = static_cast<std::int32_t>(v);
  }

  Recording r;
  r.origin = emg_path;
  r.session_id = session_id;
  r.recording_id = 1000 * session_id;
  r.n_channels = three_dc_channels;
  r.sample_rate_hz = three_dc_rate_hz;
  r.samples.resize(emg.values.size());
  for (std::size_t i = 0; i < emg.values.size(); ++i) r.samples[i] = static_cast<float>(emg.values[i]);
  r.labels = evaluation_labels(sample_ns, prompt_ns, gesture);
  return r;
}

std::unique_ptr<Source> open_longterm3dc(const std::string& root, const LongTermSelection& sel) {
  if (sel.cycles.empty() || sel.gestures.empty())
    throw Error(Exit::usage, "longterm3dc: cycles= and gestures= each need an item");
  for (auto g : sel.gestures)
    if (g >= three_dc_gestures) throw Error(Exit::usage, "longterm3dc: gesture {} is outside 0..10", g);
  for (auto c : sel.cycles)
    if (c > 9) throw Error(Exit::usage, "longterm3dc: cycle {} is outside 0..9 (the dataset has 0..3)", c);
  detail::require_folder(root, "Long-term 3DC root folder", "give the folder that holds Participant<P>/");
  const fs::path participant = fs::path(root) / fmt::format("Participant{}", sel.participant);
  detail::require_folder(participant.string(), "Long-term 3DC participant folder",
                         fmt::format("check participant= ({}) and the root; {}", sel.participant, layout_hint));

  std::vector<LongTermSession> sessions = sel.sessions;
  if (sessions.empty()) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(participant, ec)) {
      if (!e.is_directory()) continue;
      const std::string name = e.path().filename().string();
      if (!name.starts_with("Training") && !name.starts_with("Evaluation")) continue;
      try {
        sessions.push_back(parse_longterm_session(name));
      } catch (const Error&) {
        // Not a session folder (e.g. "Training_old"): not ours to read.
      }
    }
    if (ec) throw Error(Exit::data, "{}: cannot list the folder: {}", participant.string(), ec.message());
    if (sessions.empty())
      throw Error(Exit::data, "{}: holds no Training<T> or Evaluation<E> folder; {}", participant.string(), layout_hint);
    // By day, the training session first, then the evaluations: the order they were recorded.
    std::sort(sessions.begin(), sessions.end(), [](const LongTermSession& a, const LongTermSession& b) {
      if (a.day() != b.day()) return a.day() < b.day();
      if (a.kind != b.kind) return a.kind == LongTermSession::Kind::training;
      return a.index < b.index;
    });
  } else {
    for (std::size_t i = 0; i < sessions.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (sessions[i].session_id() == sessions[j].session_id())
          throw Error(Exit::usage, "longterm3dc: session {} is selected twice", sessions[i].folder());
  }

  struct Item {
    std::uint32_t session_id, cycle, gesture;
    bool evaluation;
    std::string path;
  };
  std::vector<Item> items;
  for (const auto& s : sessions) {
    const fs::path dir = participant / s.folder();
    detail::require_folder(dir.string(), "Long-term 3DC session folder",
                           fmt::format("check session= (the authors drop Training1, Evaluation2 and Evaluation3 of "
                                       "Participant0 and Participant2); {}", layout_hint));
    if (s.kind == LongTermSession::Kind::evaluation) {
      for (const char* f : {"3dc_EMG_gesture.txt", "3dc_EMG_Timestamp_gesture.txt", "timestamps.txt", "gesture_asked.txt"})
        detail::require_file((dir / f).string(), "Long-term 3DC evaluation file", layout_hint);
      items.push_back({s.session_id(), 0, 0, true, dir.string()});
      continue;
    }
    const fs::path emg = dir / "EMG";
    detail::require_folder(emg.string(), "Long-term 3DC training EMG folder", layout_hint);
    for (auto c : sel.cycles)
      for (auto g : sel.gestures) {
        const fs::path f = emg / fmt::format("3dc_EMG_gesture_{}_{}.txt", c, g);
        detail::require_file(f.string(), "Long-term 3DC training file",
                             fmt::format("select the cycles and gestures recorded with cycles= and gestures=; {}",
                                         layout_hint));
        items.push_back({s.session_id(), c, g, false, f.string()});
      }
  }
  detail::apply_order(
      items, sel.order, sel.seed,
      [](const Item& i) { return std::pair{i.session_id, i.evaluation ? ~std::uint32_t{0} : i.cycle}; },
      [](const Item& i) { return i.session_id; });

  std::vector<detail::ListSource::Loader> loaders;
  for (auto& i : items) {
    if (i.evaluation)
      loaders.emplace_back([i] { return read_longterm_evaluation(i.path, i.session_id); });
    else
      loaders.emplace_back([i] {
        return read_3dc_file(i.path, i.session_id, three_dc_recording_id(i.session_id, i.cycle, i.gesture),
                             static_cast<std::int32_t>(i.gesture));
      });
  }
  SourceInfo info;
  std::string names;
  for (const auto& s : sessions) names += (names.empty() ? "" : ", ") + s.folder();
  info.description = fmt::format("longterm3dc participant {} ({}) under {}, {} order", sel.participant, names, root,
                                 nick(sel.order));
  info.n_channels = three_dc_channels;
  info.sample_rate_hz = three_dc_rate_hz;
  return std::make_unique<detail::ListSource>(std::move(info), std::move(loaders));
}

}  // namespace myoflow::ingest
