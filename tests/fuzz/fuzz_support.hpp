#pragma once
// What every fuzz target shares: the input as a file (for parsers that take a path), and the one
// outcome a parser of outside data may have besides success: myoflow::Error. Anything else (a
// crash, a sanitizer report, another exception, a timeout, an allocation beyond the fuzzer's
// -rss_limit_mb) is a finding.

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "myoflow/runtime/error.hpp"

namespace myoflow::fuzz {

/// An anonymous in-memory file (memfd) whose content is replaced per input; path() opens it
/// afresh from the start, as a file on disk would. One per process; nothing touches the disk.
class MemFile {
 public:
  explicit MemFile(const char* name) : fd_(memfd_create(name, MFD_CLOEXEC)) {
    if (fd_ < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~MemFile() { ::close(fd_); }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;

  const std::string& set(const std::uint8_t* data, std::size_t size) {
    if (ftruncate(fd_, 0) != 0 || (size > 0 && pwrite(fd_, data, size, 0) != static_cast<ssize_t>(size))) {
      std::perror("memfd write");
      std::abort();
    }
    return path_;
  }
  const std::string& path() const noexcept { return path_; }

 private:
  int fd_;
  std::string path_;
};

/// Runs f; a myoflow::Error is the documented refusal and ends the input quietly, any other
/// exception escapes (libFuzzer reports it as a crash, with the input).
template <class F> void refusing(F&& f) {
  try {
    f();
  } catch (const myoflow::Error&) {
  }
}

}  // namespace myoflow::fuzz
