#pragma once
// Generic recordings: a delimited text file (CSV) or a NumPy .npy array, with the sample rate,
// the channel count and the labels given as parameters. Each file is one recording.
//
// CSV: one sample per line; every column is a channel except the label column (if any), in file
// order. Numbers are decimal (parsed as double, rounded to float32); blanks around a value are
// ignored; NaN, Inf and values beyond float32 are refused; a CR before LF is accepted; trailing
// blank lines are ignored, blank lines elsewhere are refused. Labels must be integers >= -1.
//
// NPY: a 1-D array is one channel; a 2-D array is [sample][channel] (sample-major) or
// [channel][sample] (channel-major). Any dtype read_npy accepts; <f8 is rounded to float32.
// Labels, if given, are a second 1-D .npy of one integer per sample.

#include <cstdint>
#include <optional>
#include <string>

#include "myoflow/ingest/recording.hpp"

namespace myoflow::ingest {

struct CsvOptions {
  double sample_rate_hz = 0.0;                 // required: > 0
  std::optional<std::uint32_t> n_channels;     // if set, the file must agree
  std::optional<std::uint32_t> label_column;   // 0-based column index
  bool label_column_last = false;              // the label is the last column
  std::int32_t label = -1;                     // every sample's label when there is no label column
  std::uint32_t skip_rows = 0;                 // header lines to skip
  char delimiter = ',';
  std::uint32_t session_id = 0;
  std::uint32_t recording_id = 0;
};

/// Throws Error(Exit::data) naming the file and line; Error(Exit::usage) on impossible options.
Recording read_csv_recording(const std::string& path, const CsvOptions& options);

struct NpyOptions {
  double sample_rate_hz = 0.0;              // required: > 0
  std::optional<std::uint32_t> n_channels;  // if set, the array must agree
  bool channel_major = false;               // 2-D layout [channel][sample] instead of [sample][channel]
  std::string labels_path;                  // empty: every sample has `label`
  std::int32_t label = -1;
  std::uint32_t session_id = 0;
  std::uint32_t recording_id = 0;
};

/// Throws Error(Exit::data) naming the file and the element; Error(Exit::usage) on bad options.
Recording read_npy_recording(const std::string& path, const NpyOptions& options);

}  // namespace myoflow::ingest
