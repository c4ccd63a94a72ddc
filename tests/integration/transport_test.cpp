// Publisher and subscriber as separate processes over a real RouDi and real Cyclone DDS.
// Each test case runs in its own namespaces (tests/isolate.sh): its own RouDi, /tmp, /dev/shm
// and loopback.

#include <doctest/doctest.h>

#include <algorithm>

#include <csignal>
#include <filesystem>
#include <map>
#include <sstream>
#include <thread>

#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"
#include "harness.hpp"

using namespace myoflow::runtime;

namespace {

std::string peer_path() { return executable_dir() + "/myoflow-test-peer"; }

// One RouDi per test case, in a folder of its own.
struct Env {
  std::string dir;
  Roudi roudi;
  explicit Env(const std::vector<Mempool>& pools = default_mempools()) {
    dir = (std::filesystem::temp_directory_path() / "myoflow-it").string();
    std::filesystem::create_directories(dir);
    roudi = Roudi::start(pools, dir);
  }
};

struct Peer {
  ChildProcess process;
  std::string out, log;
};

Peer start(const Env& env, const std::string& name, std::vector<std::string> args,
           const std::vector<std::pair<std::string, std::string>>& extra_env = {}, bool expect_ready = true) {
  Peer p;
  p.out = env.dir + "/" + name + ".out";
  p.log = env.dir + "/" + name + ".log";
  ChildProcess::Options o;
  o.stdout_path = p.out;
  o.stderr_path = p.log;
  o.ready_pipe = true;
  o.env = extra_env;
  // Hermetic: the DDS configuration is the test's, never the one of the shell that runs it
  // (a CYCLONEDDS_URI without <SharedMemory> there would turn every dds case into UDP).
  const bool uri_given = std::any_of(extra_env.begin(), extra_env.end(),
                                     [](const auto& kv) { return kv.first == "CYCLONEDDS_URI"; });
  if (!uri_given) o.env.emplace_back("CYCLONEDDS_URI", std::string(myoflow::runtime::dds_config_xml(myoflow::runtime::DdsConfig::shm)));
  args.insert(args.begin(), {peer_path(), "name=" + name, "stats="});
  p.process = ChildProcess::spawn(args, o);
  if (expect_ready) REQUIRE_MESSAGE(p.process.wait_ready(20), read_file(p.log));
  return p;
}

// A peer's own arguments followed by those both peers share.
std::vector<std::string> with(std::vector<std::string> own, const std::vector<std::string>& shared) {
  own.insert(own.end(), shared.begin(), shared.end());
  return own;
}

// The key=value line the peer printed.
std::map<std::string, std::string> result(const Peer& p) {
  std::map<std::string, std::string> r;
  std::stringstream ss(read_file(p.out));
  for (std::string kv; ss >> kv;)
    if (auto eq = kv.find('='); eq != std::string::npos) r[kv.substr(0, eq)] = kv.substr(eq + 1);
  return r;
}
long num(const std::map<std::string, std::string>& r, const std::string& k) {
  auto it = r.find(k);
  REQUIRE_MESSAGE(it != r.end(), "missing " << k);
  return std::stol(it->second);
}

int finish(Peer& p, double timeout_s = 60) {
  auto code = p.process.wait(timeout_s);
  if (!code) {
    p.process.stop(2);
    FAIL_CHECK("peer did not exit in time; its log:\n" << read_file(p.log));
    return -1;
  }
  return *code;
}

void exchange(const std::string& transport, const std::string& size, int count,
              const std::vector<std::pair<std::string, std::string>>& env_vars = {}, bool extra_iox_off = false) {
  Env env;
  std::vector<std::string> common = {"topic=intact_" + size, "topic.transport=" + transport, "topic.depth=64",
                                     "size=" + size, "count=" + std::to_string(count), "rate_hz=500"};
  if (extra_iox_off) common.push_back("iox=false");
  Peer sub = start(env, "sub", with({"role=sub", "stage_id=2"}, common), env_vars);
  Peer pub = start(env, "pub", with({"role=pub", "stage_id=1"}, common), env_vars);
  CHECK_MESSAGE(finish(pub) == 0, read_file(pub.log));
  CHECK_MESSAGE(finish(sub) == 0, read_file(sub.log));
  const auto r = result(sub);
  CHECK(num(r, "received") == count);
  CHECK(num(r, "gaps") == 0);
  CHECK(num(r, "in_order") == 1);
  CHECK(num(r, "intact") == 1);
  CHECK(num(r, "end") == 1);
}

// A subscriber process that is descheduled (here: SIGSTOP) while its publisher writes the last
// messages and exits must still get every one of them once it runs again.
void stall_through_publisher_exit(const std::string& transport) {
  Env env;
  const std::vector<std::string> c = {"topic=stall", "topic.transport=" + transport, "topic.depth=128",
                                      "size=64k", "count=100", "rate_hz=250"};
  Peer sub = start(env, "sub", with({"role=sub", "stage_id=2"}, c));
  Peer pub = start(env, "pub", with({"role=pub", "stage_id=1"}, c));
  REQUIRE_MESSAGE(myoflow::test::wait_for_text(pub.log, "has a subscriber", 20), read_file(pub.log));
  // Publishing takes 400 ms; the subscriber sleeps through all of it and through the publisher's end.
  sub.process.signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  sub.process.signal(SIGCONT);
  CHECK_MESSAGE(finish(pub) == 0, read_file(pub.log));
  CHECK_MESSAGE(finish(sub) == 0, read_file(sub.log));
  const auto r = result(sub);
  CHECK(num(r, "received") == 100);
  CHECK(num(r, "end") == 1);
}

}  // namespace

TEST_SUITE("integration.transport") {

TEST_CASE("iox carries 2 KiB, 64 KiB and 1 MiB payloads intact and in order between processes") {
  SUBCASE("2 KiB") { exchange("iox", "2k", 300); }
  SUBCASE("64 KiB") { exchange("iox", "64k", 200); }
  SUBCASE("1 MiB") { exchange("iox", "1m", 50); }
}

TEST_CASE("dds over shared memory carries 2 KiB, 64 KiB and 1 MiB payloads intact and in order") {
  SUBCASE("2 KiB") { exchange("dds", "2k", 300); }
  SUBCASE("64 KiB") { exchange("dds", "64k", 200); }
  SUBCASE("1 MiB") { exchange("dds", "1m", 50); }
}

TEST_CASE("dds over UDP loopback, with no iceoryx in the peers, carries 64 KiB payloads intact and in order") {
  exchange("dds", "64k", 100, {{"CYCLONEDDS_URI", std::string(dds_config_xml(DdsConfig::udp))}}, true);
}

TEST_CASE("a subscriber stalled while its publisher ends still receives every message, over iox and dds") {
  SUBCASE("iox") { stall_through_publisher_exit("iox"); }
  SUBCASE("dds") { stall_through_publisher_exit("dds"); }
}

TEST_CASE("dds reports shared memory and loans engaged on both ends") {
  Env env;
  Peer sub = start(env, "sub", {"role=sub", "stage_id=2", "topic=shm_check", "topic.transport=dds", "count=20"});
  Peer pub = start(env, "pub", {"role=pub", "stage_id=1", "topic=shm_check", "topic.transport=dds", "count=20", "rate_hz=200"});
  REQUIRE(finish(pub) == 0);
  REQUIRE(finish(sub) == 0);
  CHECK(num(result(pub), "shm") == 1);
  CHECK(num(result(pub), "loan") == 1);
  CHECK(num(result(sub), "shm") == 1);
  CHECK(num(result(sub), "loan") == 1);
  CHECK(read_file(sub.log).find("shared memory engaged") != std::string::npos);
}

TEST_CASE("a slow consumer with drop-oldest loses messages, and every loss is counted as a seq gap") {
  Env env;
  const int count = 400;
  const std::vector<std::string> c = {"topic=slow_drop", "topic.depth=4", "topic.overflow=drop-oldest",
                                      "count=" + std::to_string(count)};
  Peer sub = start(env, "sub", with({"role=sub", "stage_id=2", "take_delay_ms=2"}, c));
  Peer pub = start(env, "pub", with({"role=pub", "stage_id=1"}, c));
  REQUIRE(finish(pub) == 0);
  REQUIRE(finish(sub) == 0);
  const auto r = result(sub);
  CHECK(num(r, "gaps") > 0);
  CHECK(num(r, "received") + num(r, "gaps") == count);  // nothing lost without being counted
  CHECK(num(r, "in_order") == 1);
  CHECK(num(r, "intact") == 1);
}

TEST_CASE("a slow consumer with block makes the publisher wait and loses nothing") {
  Env env;
  const int count = 100, delay_ms = 5, depth = 4;
  const std::vector<std::string> c = {"topic=slow_block", "topic.depth=" + std::to_string(depth),
                                      "topic.overflow=block", "count=" + std::to_string(count)};
  Peer sub = start(env, "sub", with({"role=sub", "stage_id=2", "take_delay_ms=" + std::to_string(delay_ms)}, c));
  Peer pub = start(env, "pub", with({"role=pub", "stage_id=1"}, c));
  REQUIRE(finish(pub) == 0);
  REQUIRE(finish(sub) == 0);
  const auto r = result(sub);
  CHECK(num(r, "received") == count);
  CHECK(num(r, "gaps") == 0);
  // The publisher could only finish as fast as the consumer freed its queue.
  const double elapsed_ms = std::stod(result(pub)["elapsed_ms"]);
  CHECK(elapsed_ms >= (count - depth - 2) * delay_ms);
}

TEST_CASE("SIGTERM stops a waiting node cleanly with exit code 0") {
  Env env;
  Peer sub = start(env, "sub", {"role=sub", "stage_id=2", "topic=sigterm", "timeout_s=60"});
  sub.process.signal(SIGTERM);
  const auto code = sub.process.wait(10);
  REQUIRE(code.has_value());
  CHECK(*code == 0);
  const std::string log = read_file(sub.log);
  CHECK(log.find("SIGTERM received") != std::string::npos);
  CHECK(log.find("stopped cleanly") != std::string::npos);
}

TEST_CASE("a reader refuses messages of another schema version, with a clear error") {
  Env env;
  Peer sub = start(env, "sub", {"role=sub", "stage_id=2", "topic=foreign", "timeout_s=3"});
  Peer pub = start(env, "pub", {"role=pub", "stage_id=1", "topic=foreign", "foreign_version=99", "count=20"});
  REQUIRE(finish(pub) == 0);
  REQUIRE(finish(sub) == 0);
  const auto r = result(sub);
  CHECK(num(r, "received") == 0);
  CHECK(num(r, "version_mismatch") == 20);
  CHECK(read_file(sub.log).find("refusing messages of schema version 99") != std::string::npos);
}

TEST_CASE("a payload larger than RouDi's pools is refused with an error before any loan") {
  // Pools too small for 64 KiB (and for Cyclone's 2 KiB + header): the process must exit with
  // code 78 (config) and say why, not abort inside iceoryx.
  Env env({{128, 64}, {2048 + 512, 64}});
  SUBCASE("iox") {
    Peer pub = start(env, "pub", {"role=pub", "stage_id=1", "topic=big", "size=64k"}, {}, false);
    CHECK(finish(pub) == 78);
    CHECK(read_file(pub.log).find("larger than RouDi's largest") != std::string::npos);
  }
  SUBCASE("dds over shared memory") {
    Peer pub = start(env, "pub", {"role=pub", "stage_id=1", "topic=big", "size=64k", "topic.transport=dds"}, {}, false);
    CHECK(finish(pub) == 78);
    CHECK(read_file(pub.log).find("larger than RouDi's largest") != std::string::npos);
  }
}

}  // TEST_SUITE
