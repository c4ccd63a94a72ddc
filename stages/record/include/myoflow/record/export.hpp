#pragma once
// Export: a recording's messages as arrays for other tools (NumPy, pandas, MATLAB, a
// spreadsheet). Every stream (topic) of the recording becomes, in out_dir:
//
//   npy:  <topic>/<field>.npy   one array per header and message field, one row per message
//                               (int64, or float64 for rates), plus the data arrays:
//           SampleBlock   samples.npy  float32 [samples, channels] (sample-major, the blocks in
//                                      order: `npy:<out>/raw/samples.npy?rate_hz=...` reads it back),
//                         sample_labels.npy int32 [samples]
//           FeatureFrame  values-<feature_set>.npy float32 [frames of that set, n_values]
//           Prediction    probabilities.npy float32 [predictions, n_classes]
//           ModelUpdate   model-v<version>.myom (the model file each update carried)
//   csv:  <topic>.csv           a header line and one line per message (SampleBlock: one line per
//                               sample, with its block's fields and one column per channel)
//
// Fields: seq, stream_id, session_id, recording_id, label, flags, source_time_ns,
// recorded_unix_ns (when the recorder took it), then the type's own (docs/record.md lists them).
// Only whole records are exported; damage and a torn tail are returned as problems, and the
// caller says so. Throws Error(Exit::data) for a recording that cannot be read or a stream whose
// shape changes midway (channels, n_values of one set, n_classes), Error(Exit::unavailable) for
// an output that cannot be written.

#include <string>
#include <string_view>
#include <vector>

#include "myoflow/record/reader.hpp"

namespace myoflow::record {

enum class ExportFormat { npy, csv };
ExportFormat parse_export_format(std::string_view nick);  // "npy" | "csv"; throws Error(Exit::usage)

struct ExportReport {
  std::vector<std::string> files;     // written
  std::uint64_t messages = 0;         // exported
  std::vector<Problem> problems;      // torn tails, damage, index problems met on the way
};

/// Exports the recording in file_or_dir (a segment, or a folder of segments) to out_dir.
/// topics: only these (empty: every stream).
ExportReport export_recording(const std::string& file_or_dir, const std::string& out_dir, ExportFormat format,
                              const std::vector<std::string>& topics = {});

}  // namespace myoflow::record
