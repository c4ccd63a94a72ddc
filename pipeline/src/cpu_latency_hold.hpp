#pragma once
// settings.cpu_dma_latency_us: while a graph runs, the launcher asks the kernel's PM QoS, through
// /dev/cpu_dma_latency, that no CPU enter an idle state slower to leave than that. On a guest
// with the haltpoll driver (as this project's machines) 0 keeps idle vCPUs polling instead of
// halting, so a hop's wake-up is not a VM exit and re-entry. The request lasts as long as the
// file stays open. Idle CPUs then spin: no process's CPU time, but the host's and power.

#include <string>

namespace myoflow::pipeline {

class CpuLatencyHold {
 public:
  /// Opens /dev/cpu_dma_latency and writes us; on failure holds nothing and warning() says why.
  explicit CpuLatencyHold(int us);
  ~CpuLatencyHold();
  CpuLatencyHold(const CpuLatencyHold&) = delete;
  CpuLatencyHold& operator=(const CpuLatencyHold&) = delete;

  bool held() const noexcept { return fd_ >= 0; }
  const std::string& warning() const noexcept { return warning_; }

 private:
  int fd_ = -1;
  std::string warning_;
};

}  // namespace myoflow::pipeline
