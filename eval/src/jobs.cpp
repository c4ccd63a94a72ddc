#include "myoflow/eval/jobs.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <thread>
#include <vector>

#include <fmt/format.h>

namespace myoflow::eval {

Progress::Progress(std::string what, std::size_t total, double every_s)
    : what_(std::move(what)),
      total_(total),
      tty_(::isatty(STDERR_FILENO) == 1),
      every_s_(every_s),
      start_(std::chrono::steady_clock::now()),
      last_line_(start_) {
  std::lock_guard lock(mutex_);
  draw("started");
}

Progress::~Progress() { finish(); }

void Progress::step(const std::string& done_what) {
  std::lock_guard lock(mutex_);
  if (done_ < total_) ++done_;
  const auto now = std::chrono::steady_clock::now();
  if (tty_ || done_ == total_ || std::chrono::duration<double>(now - last_line_).count() >= every_s_) {
    last_line_ = now;
    draw(done_what);
  }
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (tty_) std::fputc('\n', stderr);
  std::fflush(stderr);
}

void Progress::draw(const std::string& last) {
  constexpr std::size_t width = 30;
  const std::size_t filled = total_ == 0 ? width : done_ * width / total_;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string eta;
  if (done_ > 0 && done_ < total_) eta = fmt::format(", ~{:.0f} s left", s / static_cast<double>(done_) * static_cast<double>(total_ - done_));
  const std::string line = fmt::format("{} [{}{}] {}/{} {:.0f} s{}: {}", what_, std::string(filled, '#'),
                                       std::string(width - filled, '.'), done_, total_, s, eta, last);
  if (tty_)
    fmt::print(stderr, "\r\033[K{}", line.substr(0, 160));  // \033[K: clear what a longer line left
  else
    fmt::print(stderr, "{}\n", line);
  std::fflush(stderr);
}

void run_jobs(std::size_t n, int workers, const std::function<void(std::size_t)>& job) {
  if (workers <= 1 || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) job(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr first;
  std::mutex first_mutex;
  const auto worker = [&] {
    for (std::size_t i = next++; i < n && !failed; i = next++) {
      try {
        job(i);
      } catch (...) {
        std::lock_guard lock(first_mutex);
        if (!first) first = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> threads;
  const std::size_t count = std::min<std::size_t>(static_cast<std::size_t>(workers), n);
  for (std::size_t t = 1; t < count; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (first) std::rethrow_exception(first);
}

}  // namespace myoflow::eval
