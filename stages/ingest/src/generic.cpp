#include "myoflow/ingest/generic.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"
#include "text_table.hpp"

namespace myoflow::ingest {

namespace {

void check_rate(double rate_hz, std::string_view what) {
  if (!(rate_hz > 0.0 && std::isfinite(rate_hz)))
    throw Error(Exit::usage, "{}: rate_hz={} must be a positive sample rate in Hz", what, rate_hz);
}

bool valid_label(double v) noexcept {
  return std::isfinite(v) && v == std::floor(v) && v >= -1.0 && v <= std::numeric_limits<std::int32_t>::max();
}

}  // namespace

Recording read_csv_recording(const std::string& path, const CsvOptions& o) {
  check_rate(o.sample_rate_hz, path);
  detail::TextTableSpec spec;
  spec.delimiter = o.delimiter;
  spec.skip_rows = o.skip_rows;
  spec.hint = "fix the file, or set skip_rows= to skip header lines and delimiter= for another separator";
  const detail::TextTable t = detail::read_text_table(path, spec);

  std::optional<std::size_t> label_col;
  if (o.label_column_last) label_col = t.n_columns - 1;
  if (o.label_column) {
    if (*o.label_column >= t.n_columns)
      throw Error(Exit::data, "{}:{}: label_column={} (0-based) but the line has {} columns; set label_column= "
                  "to a column index below {}", path, t.first_line, *o.label_column, t.n_columns, t.n_columns);
    label_col = *o.label_column;
  }
  const std::size_t channels = t.n_columns - (label_col ? 1 : 0);
  if (channels == 0)
    throw Error(Exit::data, "{}:{}: the only column is the label column: there is no channel", path, t.first_line);
  if (o.n_channels && *o.n_channels != channels)
    throw Error(Exit::data, "{}:{}: has {} channel columns{}, but channels={}; check the file or the parameters",
                path, t.first_line, channels, label_col ? fmt::format(" besides label column {}", *label_col) : "",
                *o.n_channels);

  Recording r;
  r.origin = path;
  r.session_id = o.session_id;
  r.recording_id = o.recording_id;
  r.n_channels = static_cast<std::uint32_t>(channels);
  r.sample_rate_hz = o.sample_rate_hz;
  r.samples.reserve(t.n_rows * channels);
  r.labels.reserve(t.n_rows);
  for (std::size_t row = 0; row < t.n_rows; ++row) {
    const double* v = &t.values[row * t.n_columns];
    for (std::size_t c = 0; c < t.n_columns; ++c) {
      if (label_col && c == *label_col) continue;
      r.samples.push_back(static_cast<float>(v[c]));
    }
    if (label_col) {
      const double l = v[*label_col];
      if (!valid_label(l))
        throw Error(Exit::data, "{}:{}: column {} (0-based): label {} is not an integer >= -1 (-1 = unknown); "
                    "fix the file or choose another label_column=", path, t.first_line + row, *label_col, l);
      r.labels.push_back(static_cast<std::int32_t>(l));
    } else {
      r.labels.push_back(o.label);
    }
  }
  return r;
}

Recording read_npy_recording(const std::string& path, const NpyOptions& o) {
  check_rate(o.sample_rate_hz, path);
  const runtime::NpyArray a = runtime::read_npy(path);
  std::size_t n = 0, channels = 0;
  if (a.shape.size() == 1) {
    n = a.shape[0];
    channels = 1;
  } else if (a.shape.size() == 2) {
    n = o.channel_major ? a.shape[1] : a.shape[0];
    channels = o.channel_major ? a.shape[0] : a.shape[1];
  } else {
    throw Error(Exit::data, "{}: has shape ({}): expected 1-D (one channel) or 2-D ({}); reshape it", path,
                fmt::join(a.shape, ", "), o.channel_major ? "[channel][sample]" : "[sample][channel]");
  }
  if (n == 0 || channels == 0)
    throw Error(Exit::data, "{}: has shape ({}): no samples; give a recording with at least one sample", path,
                fmt::join(a.shape, ", "));
  if (o.n_channels && *o.n_channels != channels)
    throw Error(Exit::data, "{}: has shape ({}), i.e. {} channels as {}, but channels={}; check the file, the "
                "parameters, or layout=", path, fmt::join(a.shape, ", "), channels,
                o.channel_major ? "channel-major" : "sample-major", *o.n_channels);
  Recording r;
  r.origin = path;
  r.session_id = o.session_id;
  r.recording_id = o.recording_id;
  r.n_channels = static_cast<std::uint32_t>(channels);
  r.sample_rate_hz = o.sample_rate_hz;
  r.samples.resize(n * channels);
  for (std::size_t s = 0; s < n; ++s)
    for (std::size_t c = 0; c < channels; ++c) {
      const double v = a.values[o.channel_major ? c * n + s : s * channels + c];
      const auto f = static_cast<float>(v);
      if (!std::isfinite(f))
        throw Error(Exit::data, "{}: sample {} channel {} is {}{}; clean the recording (e.g. interpolate the gap) "
                    "before ingesting it", path, s, c, v, std::isfinite(v) ? ", beyond the float32 range" : "");
      r.samples[s * channels + c] = f;
    }
  if (o.labels_path.empty()) {
    r.labels.assign(n, o.label);
    return r;
  }
  const runtime::NpyArray l = runtime::read_npy(o.labels_path);
  const bool shape_ok = (l.shape.size() == 1 && l.shape[0] == n) || (l.shape.size() == 2 && l.shape[0] == n && l.shape[1] == 1);
  if (!shape_ok)
    throw Error(Exit::data, "{}: has shape ({}) but {} has {} samples; labels must be one integer per sample", o.labels_path,
                fmt::join(l.shape, ", "), path, n);
  r.labels.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!valid_label(l.values[i]))
      throw Error(Exit::data, "{}: element {} is {}, not an integer label >= -1 (-1 = unknown); fix the labels",
                  o.labels_path, i, l.values[i]);
    r.labels[i] = static_cast<std::int32_t>(l.values[i]);
  }
  return r;
}

}  // namespace myoflow::ingest
