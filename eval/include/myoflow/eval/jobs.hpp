#pragma once
// How `myoflow eval` spreads its work: participants (or subjects) are independent jobs run on N
// worker threads, and a progress bar on stderr counts finished steps. Each job writes only its
// own result slot, and the protocol reads the slots in job order afterwards, so the tables do
// not depend on the number of workers or on which finished first.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>

namespace myoflow::eval {

/// A progress bar over `total` steps: on a terminal one line rewritten in place, otherwise a
/// plain line at most every `every_s` seconds (and at the end), so CI logs stay short.
/// Thread-safe: workers call step() as they finish something.
class Progress {
 public:
  Progress(std::string what, std::size_t total, double every_s = 10);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void step(const std::string& done_what);
  void finish();

 private:
  void draw(const std::string& last);
  std::string what_;
  std::size_t total_, done_ = 0;
  bool tty_, finished_ = false;
  double every_s_;
  std::chrono::steady_clock::time_point start_, last_line_;
  std::mutex mutex_;
};

/// Runs job(i) for i in [0, n) on min(workers, n) threads (workers <= 1: on this thread, in
/// order). The first exception a job throws is rethrown here once every worker has stopped;
/// jobs not yet started are then skipped.
void run_jobs(std::size_t n, int workers, const std::function<void(std::size_t)>& job);

}  // namespace myoflow::eval
