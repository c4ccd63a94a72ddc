#include "cpu_latency_hold.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

#include <fmt/format.h>

namespace myoflow::pipeline {

CpuLatencyHold::CpuLatencyHold(int us) {
  const char* path = "/dev/cpu_dma_latency";
  fd_ = ::open(path, O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) {
    warning_ = fmt::format("settings.cpu_dma_latency_us={}: cannot open {} ({}; it needs root): idle CPUs may sleep "
                           "deeply, and each hop pays their wake-up",
                           us, path, std::strerror(errno));
    return;
  }
  const std::int32_t value = us;  // the kernel reads a binary 32-bit value
  if (::write(fd_, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    warning_ = fmt::format("settings.cpu_dma_latency_us={}: writing {} failed ({})", us, path, std::strerror(errno));
    ::close(fd_);
    fd_ = -1;
  }
}

CpuLatencyHold::~CpuLatencyHold() {
  if (fd_ >= 0) ::close(fd_);  // closing ends the request
}

}  // namespace myoflow::pipeline
