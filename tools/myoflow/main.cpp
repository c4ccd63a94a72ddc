// myoflow: the command-line tool. `myoflow --help` lists what it does.

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/roudi_config.hpp"
#include "myoflow/schemas.hpp"

using namespace myoflow;

int main(int argc, char** argv) {
  CLI::App app{"myoflow: real-time sEMG gesture recognition that recalibrates itself across days"};
  app.require_subcommand(1);
  log::set_source("myoflow");

  tool::DemoOptions demo;
  auto* demo_cmd = app.add_subcommand("demo", "run the demo graph (ingest -> relay -> sink) under RouDi and print its summary");
  demo_cmd->add_option("--duration", demo.duration_s, "seconds of signal")->capture_default_str();
  demo_cmd->add_option("--transport", demo.transport, "transport of every edge: iox or dds")->capture_default_str();
  demo_cmd->add_option("--pace", demo.pace, "realtime, fast or x<factor>")->capture_default_str();
  demo_cmd->add_option("--work-dir", demo.work_dir, "folder for the stages' logs (default: a new one under /tmp)");

  auto* roudi_cmd = app.add_subcommand("roudi-config", "print the RouDi TOML with pools sized from the schemas");

  auto* bench = app.add_subcommand("bench", "benchmarks");
  bench->require_subcommand(1);
  tool::BenchTransportOptions bt;
  auto* bt_cmd = bench->add_subcommand("transport", "one-way and round-trip latency of iceoryx, DDS over shared memory and DDS over UDP loopback");
  bt_cmd->add_option("--count", bt.count, "measured messages per case")->capture_default_str();
  bt_cmd->add_option("--warmup", bt.warmup, "messages not measured, per case")->capture_default_str();
  bt_cmd->add_option("--rate", bt.rate_hz, "messages per second at most")->capture_default_str();
  bt_cmd->add_option("--sizes", bt.sizes, "payload sizes: any of 2k,64k,1m")->capture_default_str();
  bt_cmd->add_option("--paths", bt.paths, "any of iox,dds-shm,dds-udp")->capture_default_str();
  bt_cmd->add_option("--out", bt.out_dir, "folder for results.csv and results.md")->capture_default_str();

  auto* version = app.add_subcommand("version", "print the version and schema version");

  CLI11_PARSE(app, argc, argv);
  try {
    if (demo_cmd->parsed()) return tool::run_demo(demo);
    if (roudi_cmd->parsed()) {
      fmt::print("{}", runtime::render_roudi_toml(runtime::default_mempools()));
      return 0;
    }
    if (bt_cmd->parsed()) return tool::run_bench_transport(bt);
    if (version->parsed()) {
      fmt::print("myoflow {} (schema version {})\n", MYOFLOW_VERSION, msg::schema_version);
      return 0;
    }
  } catch (const Error& e) {
    log::error("{}", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    log::error("internal error: {}", e.what());
    return static_cast<int>(Exit::software);
  }
  return 0;
}
