#pragma once
// The subcommands of the `myoflow` tool, one file each.

#include <string>

namespace myoflow::tool {

struct DemoOptions {
  double duration_s = 10;
  std::string transport = "iox";  // of every edge
  std::string pace = "realtime";
  std::string work_dir;           // logs; "" = a fresh folder under /tmp
};
int run_demo(const DemoOptions& o);

struct BenchTransportOptions {
  int count = 2000;
  int warmup = 100;
  double rate_hz = 1000;
  std::string sizes = "2k,64k,1m";
  std::string paths = "iox,dds-shm,dds-udp";
  std::string out_dir = "results/transport";
};
int run_bench_transport(const BenchTransportOptions& o);

}  // namespace myoflow::tool
