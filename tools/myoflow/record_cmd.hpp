#pragma once
// `myoflow record info` and `myoflow record export`: what a recording holds, and its messages as
// .npy or CSV (docs/record.md).

#include <string>
#include <vector>

namespace myoflow::tool {

struct RecordInfoOptions {
  std::string path;  // a segment or a folder of segments
};
/// Prints every segment's header, streams, counts, index, trailer and problems, then per stream
/// over the recording. Exit 0 if every record is whole and the index agrees (a torn tail is
/// reported, not an error), 65 (data) if anything is damaged.
int run_record_info(const RecordInfoOptions& o);

struct RecordExportOptions {
  std::string path;
  std::string out;
  std::string format = "npy";
  std::vector<std::string> topics;  // empty: all
};
int run_record_export(const RecordExportOptions& o);

}  // namespace myoflow::tool
