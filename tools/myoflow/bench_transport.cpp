// `myoflow bench transport`: one-way latency of the three paths a myoflow edge can take, for
// payloads of 2 KiB, 64 KiB and 1 MiB, side by side in one run:
//   iox      iceoryx C API, zero copy, WaitSet wake-up
//   dds-shm  Cyclone DDS over iceoryx shared memory, loaned samples
//   dds-udp  Cyclone DDS over UDP loopback, copying and serialising
// and, beside iox and dds-shm, the same exchange through the raw API alone (myoflow-bench-raw-iox,
// myoflow-bench-raw-dds: bench/transport), with ours over raw per payload. Every case runs in
// each of --rounds rounds; ours and the raw peer take turns, the order flipped every round, so
// that a change of the host's state lands on both sides of a round. The report gives each
// round's ratio and their median.
// Each case is two processes (myoflow-bench-pingpong ping and pong). The UDP datagrams the case
// sent (from /proc/net/snmp) show whether shared memory really carried the payload.

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "bench_report.hpp"
#include "commands.hpp"
#include "myoflow/plot/bars.hpp"
#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/text.hpp"
#include "myoflow/runtime/roudi.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::tool {
using namespace runtime;

namespace {

std::uint64_t udp_out_datagrams() {
  // /proc/net/snmp has a "Udp:" header line with field names, then a "Udp:" line of values.
  std::ifstream in("/proc/net/snmp");
  std::string names, values, line;
  while (std::getline(in, line))
    if (line.rfind("Udp:", 0) == 0) (names.empty() ? names : values) = line;
  const auto n = split_list(names, ' '), v = split_list(values, ' ');
  for (std::size_t i = 0; i < n.size() && i < v.size(); ++i)
    if (n[i] == "OutDatagrams") return std::stoull(v[i]);
  return 0;
}

std::map<std::string, std::string> parse_result(const std::string& line) {
  std::map<std::string, std::string> r;
  for (const auto& kv : split_list(line, ' ')) {
    const auto eq = kv.find('=');
    if (eq != std::string::npos) r[kv.substr(0, eq)] = kv.substr(eq + 1);
    if (eq != std::string::npos) r[kv.substr(0, eq)].erase(r[kv.substr(0, eq)].find_last_not_of("\n") + 1);
  }
  return r;
}

double us(const std::map<std::string, std::string>& r, const std::string& key) {
  auto it = r.find(key);
  return it == r.end() ? -1.0 : std::stod(it->second) / 1e3;
}

}  // namespace

int run_bench_transport(const BenchTransportOptions& o) {
  const auto sizes = split_list(o.sizes);
  const auto paths = split_list(o.paths);
  const std::string dir = results_dir(o.out_dir);
  Roudi roudi;
  if (!roudi_running()) roudi = Roudi::start(default_mempools(), dir);
  const std::string exe = executable_dir() + "/myoflow-bench-pingpong";
  // What our ping sends per size: the raw iceoryx peer sends as many bytes.
  const auto payload_bytes = [](const std::string& size) -> std::size_t {
    return size == "2k" ? sizeof(msg::BenchPayload2k) : size == "64k" ? sizeof(msg::BenchPayload64k) : sizeof(msg::BenchPayload1m);
  };

  if (o.rounds < 1) throw Error(Exit::usage, "--rounds {}: at least 1", o.rounds);
  struct Row {
    int round;
    std::string path, size;
    std::map<std::string, std::string> r;
    std::uint64_t datagrams;
  };
  std::vector<Row> rows;
  int round = 1;
  // One case: pong started and ready, then ping run to its end; its result line, and the UDP
  // datagrams sent meanwhile (shared memory sends none with the payload).
  auto run_case = [&](const std::string& path, const std::string& size, std::vector<std::string> pong_argv,
                      std::vector<std::string> ping_argv, DdsConfig dds) {
    ChildProcess::Options po;
    po.env = {{"CYCLONEDDS_URI", std::string(dds_config_xml(dds))}};
    const std::string tag = o.rounds > 1 ? fmt::format("{}-{}-r{}", path, size, round) : path + "-" + size;
    po.stderr_path = dir + "/" + tag + "-pong.log";
    po.ready_pipe = true;
    auto pong = ChildProcess::spawn(pong_argv, po);
    if (!pong.wait_ready(30)) throw Error(Exit::unavailable, "pong for {} did not start: see {}", tag, po.stderr_path);
    const std::uint64_t udp_before = udp_out_datagrams();
    po.stderr_path = dir + "/" + tag + "-ping.log";
    po.stdout_path = dir + "/" + tag + "-ping.out";
    po.ready_pipe = false;
    auto ping = ChildProcess::spawn(ping_argv, po);
    const double budget_s = 30 + (o.count + o.warmup) * (1.0 / o.rate_hz + 0.01);
    const auto code = ping.wait(budget_s);
    const std::uint64_t datagrams = udp_out_datagrams() - udp_before;
    pong.stop(5);
    if (!code || *code != 0)
      throw Error(Exit::software, "ping for {} failed ({}); its log:\n{}", tag,
                  code ? fmt::format("exit {}", *code) : "timed out", read_file(dir + "/" + tag + "-ping.log"));
    rows.push_back({round, path, size, parse_result(read_file(po.stdout_path)), datagrams});
    log::info("{}: one-way p50 {:.1f} µs", tag, us(rows.back().r, "one_way_p50_ns"));
  };
  const std::string raw_iox = executable_dir() + "/myoflow-bench-raw-iox";
  const std::string raw_dds = executable_dir() + "/myoflow-bench-raw-dds";
  const std::string n = std::to_string(o.count), w = std::to_string(o.warmup), hz = fmt::format("{}", o.rate_hz);
  for (const auto& path : paths)
    if (path != "iox" && path != "dds-shm" && path != "dds-udp")
      throw Error(Exit::usage, "path '{}' is not one of iox, dds-shm, dds-udp", path);
  for (const auto& size : sizes)
    if (size != "2k" && size != "64k" && size != "1m") throw Error(Exit::usage, "size '{}' is not one of 2k, 64k, 1m", size);
  for (round = 1; round <= o.rounds; ++round) {
    for (const auto& path : paths) {
      for (const auto& size : sizes) {
        std::vector<std::string> common = {
            "size=" + size, std::string("transport=") + (path == "iox" ? "iox" : "dds"), "stats=",
            fmt::format("count={}", o.count), fmt::format("warmup={}", o.warmup), fmt::format("rate_hz={}", o.rate_hz)};
        if (path == "dds-udp") common.push_back("iox=false");
        auto pong_argv = common, ping_argv = common;
        pong_argv.insert(pong_argv.begin(), {exe, "role=pong", "name=pong", "stage_id=2"});
        ping_argv.insert(ping_argv.begin(), {exe, "role=ping", "name=ping", "stage_id=1"});
        const DdsConfig dds = path == "dds-udp" ? DdsConfig::udp : DdsConfig::shm;
        // The same exchange through the raw API alone, next to ours in the same state of the
        // machine: after it in odd rounds, before it in even ones.
        const auto raw_case = [&] {
          if (o.raw && path == "iox") {
            const std::string bytes = std::to_string(payload_bytes(size)), reply = std::to_string(payload_bytes("2k"));
            run_case("iox-raw", size, {raw_iox, "pong", bytes, reply, n, w, hz},
                     {raw_iox, "ping", bytes, reply, n, w, hz}, dds);
          }
          if (o.raw && path == "dds-shm")
            run_case("dds-shm-raw", size, {raw_dds, "pong", size, n, w, hz}, {raw_dds, "ping", size, n, w, hz}, dds);
        };
        if (round % 2 == 0) raw_case();
        run_case(path, size, pong_argv, ping_argv, dds);
        if (round % 2 == 1) raw_case();
      }
    }
  }
  // One case's rows (one per round), and the median of a quantile over them.
  const auto rounds_of = [&](const std::string& path, const std::string& size) {
    std::vector<const Row*> c;
    for (const auto& row : rows)
      if (row.path == path && row.size == size) c.push_back(&row);
    return c;
  };
  const auto median_us = [&](const std::vector<const Row*>& c, const char* key) {
    std::vector<double> v;
    for (const Row* row : c) v.push_back(us(row->r, key));
    return median(v);
  };
  std::vector<std::pair<std::string, std::string>> cases;  // (path, size) in the order of the run
  for (const auto& row : rows)
    if (std::find(cases.begin(), cases.end(), std::pair(row.path, row.size)) == cases.end())
      cases.emplace_back(row.path, row.size);

  std::ofstream csv(dir + "/results.csv");
  csv << "round,path,size,received,lost,one_way_p50_us,one_way_p90_us,one_way_p99_us,one_way_max_us,rtt_p50_us,rtt_p99_us,"
         "shm,loan,udp_datagrams\n";
  std::string md = fmt::format(
      "One-way latency, {} messages per case at {} Hz after {} warm-up, one message in flight; {} round(s){}.\n\n"
      "| path | payload | round | p50 µs | p90 µs | p99 µs | max µs | RTT p50 µs | lost | shm | loan | UDP datagrams |\n"
      "|---|---|---:|---:|---:|---:|---:|---:|---:|---|---|---:|\n",
      o.count, o.rate_hz, o.warmup, o.rounds,
      o.rounds > 1 ? ", ours and the raw peer taking turns (ours first in odd rounds)" : "");
  for (const auto& row : rows) {
    const auto& r = row.r;
    auto get = [&](const char* k) { auto it = r.find(k); return it == r.end() ? std::string("?") : it->second; };
    csv << fmt::format("{},{},{},{},{},{:.2f},{:.2f},{:.2f},{:.2f},{:.2f},{:.2f},{},{},{}\n", row.round, row.path, row.size,
                       get("received"), get("lost"), us(r, "one_way_p50_ns"), us(r, "one_way_p90_ns"),
                       us(r, "one_way_p99_ns"), us(r, "one_way_max_ns"), us(r, "rtt_p50_ns"), us(r, "rtt_p99_ns"),
                       get("shm"), get("loan"), row.datagrams);
    md += fmt::format("| {} | {} | {} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {} | {} | {} | {} |\n", row.path,
                      row.size, row.round, us(r, "one_way_p50_ns"), us(r, "one_way_p90_ns"), us(r, "one_way_p99_ns"),
                      us(r, "one_way_max_ns"), us(r, "rtt_p50_ns"), get("lost"), get("shm") == "1" ? "yes" : "no",
                      get("loan") == "1" ? "yes" : "no", row.datagrams);
  }
  // Zero-copy evidence: how the median grows from the smallest to the largest payload.
  md += fmt::format("\nGrowth of the median from the smallest to the largest payload (1.0 = flat, as zero copy should "
                    "be){}:\n\n", o.rounds > 1 ? "; p50 medians over the rounds" : "");
  for (const auto& path : paths) {
    const std::pair<std::string, std::string>*first = nullptr, *last = nullptr;
    for (const auto& c : cases)
      if (c.first == path) {
        if (first == nullptr) first = &c;
        last = &c;
      }
    if (first != nullptr && last != first)
      md += fmt::format("- {}: {} -> {}: x{:.2f}\n", path, first->second, last->second,
                        median_us(rounds_of(path, last->second), "one_way_p50_ns") /
                            median_us(rounds_of(path, first->second), "one_way_p50_ns"));
  }
  // Ours over the raw API, per payload and round; then the median of each round's ratio.
  std::string ratios, summary;
  for (const auto& [ours, raw] : {std::pair<std::string, std::string>{"iox", "iox-raw"}, {"dds-shm", "dds-shm-raw"}})
    for (const auto& size : sizes) {
      std::vector<double> p50s, p99s;
      for (const Row* a : rounds_of(ours, size))
        for (const Row* b : rounds_of(raw, size))
          if (b->round == a->round) {
            p50s.push_back(us(a->r, "one_way_p50_ns") / us(b->r, "one_way_p50_ns"));
            p99s.push_back(us(a->r, "one_way_p99_ns") / us(b->r, "one_way_p99_ns"));
            ratios += fmt::format("| {} | {} | {} | {:.1f} | {:.1f} | {:.2f} | {:.1f} | {:.1f} | {:.2f} |\n", ours, size,
                                  a->round, us(a->r, "one_way_p50_ns"), us(b->r, "one_way_p50_ns"), p50s.back(),
                                  us(a->r, "one_way_p99_ns"), us(b->r, "one_way_p99_ns"), p99s.back());
          }
      if (!p50s.empty())
        summary += fmt::format("| {} | {} | {} | {} |\n", ours, size, median_range(p50s), median_range(p99s));
    }
  if (!ratios.empty()) {
    md += "\nmyoflow over the raw API, same payload, same round (iox-raw: the iceoryx C API alone, its WaitSet wake-up; "
          "dds-shm-raw: Cyclone DDS alone, loans on shared memory, its own waitset):\n\n"
          "| path | payload | round | p50 µs | raw p50 µs | p50 ratio | p99 µs | raw p99 µs | p99 ratio |\n"
          "|---|---|---:|---:|---:|---:|---:|---:|---:|\n" + ratios;
    md += "\nThe ratios over the rounds, median (min–max): the run's figure.\n\n"
          "| path | payload | p50 ratio | p99 ratio |\n|---|---|---|---|\n" + summary;
  }
  std::string cpu_line;
  std::ofstream(dir + "/machine.txt") << machine_summary(o.command_line, cpu_line);
  md = fmt::format("# Transport: one-way latency\n\nCommand: `{}`  \nMachine: {} (machine.txt)\n\n", o.command_line,
                   cpu_line) + md;
  md += "\nFiles: results.csv, results.md, latency.svg (one-way p50 and p99 per case), machine.txt; "
        "<path>-<size>-ping.log and -pong.log, each process's log.\n";
  std::vector<plot::BarRow> bars;
  for (const auto& [path, size] : cases) {
    const auto c = rounds_of(path, size);
    bars.push_back({path + ", " + size, {median_us(c, "one_way_p50_ns"), median_us(c, "one_way_p99_ns")}});
  }
  std::ofstream(dir + "/latency.svg")
      << plot::bar_svg(fmt::format("One-way latency per transport and payload ({} messages each; medians over {} "
                                   "round(s))", o.count, o.rounds),
                       {"p50", "p99"}, bars);
  std::ofstream(dir + "/results.md") << md;
  fmt::print("{}\nresults: {}/results.csv, results.md, latency.svg, machine.txt\n", md, dir);
  return 0;
}

}  // namespace myoflow::tool
