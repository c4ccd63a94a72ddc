// Shared memory limited to a group (settings.shm_group, docs/reliability.md "Security"): RouDi
// runs under the group, its socket and segments are the group's and nobody else's, a member
// publishes and subscribes, and a process outside the group cannot even register, let alone
// publish or read a chunk. The test group lives in this test's private mount namespace only
// (isolate.sh): a copy of /etc/group with one more line is bind-mounted over it.

#include <doctest/doctest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"

using namespace myoflow::runtime;

namespace {

constexpr const char* group_name = "myoflowtest";
constexpr int group_id = 4242;
constexpr int member_id = 65534;    // nobody, listed as a member of the test group
constexpr int outsider_id = 4243;   // a user in no group of ours

int run(const std::vector<std::string>& argv, const std::string& log) {
  ChildProcess::Options o;
  o.stdout_path = log;
  o.stderr_path = log;
  auto p = ChildProcess::spawn(argv, o);
  const auto code = p.wait(60);
  REQUIRE_MESSAGE(code.has_value(), argv[0] << " did not end: " << read_file(log));
  return *code;
}

// argv run as uid `user` with `gid` as its only group (util-linux setpriv).
std::vector<std::string> as(int user, int gid, std::vector<std::string> argv) {
  argv.insert(argv.begin(), {"setpriv", "--reuid=" + std::to_string(user), "--regid=" + std::to_string(gid),
                             "--clear-groups"});
  return argv;
}

std::map<std::string, std::string> key_values(const std::string& text) {
  std::map<std::string, std::string> r;
  std::stringstream ss(text);
  for (std::string kv; ss >> kv;)
    if (auto eq = kv.find('='); eq != std::string::npos) r[kv.substr(0, eq)] = kv.substr(eq + 1);
  return r;
}

mode_t mode_of(const std::string& path, gid_t* gid) {
  struct stat st {};
  REQUIRE_MESSAGE(::stat(path.c_str(), &st) == 0, path << " is missing");
  *gid = st.st_gid;
  return st.st_mode & 0777;
}

}  // namespace

TEST_SUITE("integration.security") {

TEST_CASE("with shm_group only the group's members reach RouDi and its segments, an outsider cannot publish") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-security").string();
  std::filesystem::create_directories(dir);
  std::filesystem::permissions(dir, std::filesystem::perms::all);  // the peers' runtime names live in /tmp
  {
    std::ofstream g(dir + "/group");
    // iceoryx grants segment access by the user's groups as /etc/group lists them (by name), the
    // kernel grants the socket and the files by the process's groups: a member needs both.
    g << read_file("/etc/group") << group_name << ":x:" << group_id << ":nobody\n";
  }
  REQUIRE(run({"mount", "--bind", dir + "/group", "/etc/group"}, dir + "/mount.log") == 0);

  Roudi roudi = Roudi::start(default_mempools(), dir, 10, group_name);
  // RouDi's socket, its management segment and the payload segment: the group's, never others'.
  for (const std::string& path : std::vector<std::string>{"/tmp/roudi", "/dev/shm/iceoryx_mgmt", std::string("/dev/shm/") + group_name}) {
    gid_t gid = 0;
    const mode_t mode = mode_of(path, &gid);
    INFO(path << " mode " << std::oct << mode << std::dec << " group " << gid);
    CHECK((mode & 0007) == 0);
    if (path != "/dev/shm/iceoryx_mgmt") CHECK(gid == static_cast<gid_t>(group_id));
  }

  const std::string peer = executable_dir() + "/myoflow-test-peer";
  const std::vector<std::string> common = {"topic=guarded", "topic.transport=iox", "stats=", "count=50", "rate_hz=500"};
  auto with = [&](std::vector<std::string> a) {
    a.insert(a.end(), common.begin(), common.end());
    return a;
  };

  SUBCASE("a member publishes and a member receives every message") {
    ChildProcess::Options o;
    o.stdout_path = dir + "/sub.out";
    o.stderr_path = dir + "/sub.log";
    o.ready_pipe = true;
    auto sub = ChildProcess::spawn(as(member_id, group_id, with({peer, "role=sub", "name=member_sub", "stage_id=2"})), o);
    REQUIRE_MESSAGE(sub.wait_ready(20), read_file(o.stderr_path));
    CHECK_MESSAGE(run(as(member_id, group_id, with({peer, "role=pub", "name=member_pub", "stage_id=1"})),
                      dir + "/pub.log") == 0,
                  read_file(dir + "/pub.log"));
    const auto code = sub.wait(30);
    REQUIRE(code.has_value());
    CHECK_MESSAGE(*code == 0, read_file(o.stderr_path));
    const auto r = key_values(read_file(o.stdout_path));
    CHECK(r.at("received") == "50");
    CHECK(r.at("intact") == "1");
  }

  SUBCASE("an outsider is refused at once with the reason, and cannot read the payload segment") {
    const std::string log = dir + "/outsider.log";
    const int code = run(as(outsider_id, outsider_id, with({peer, "role=pub", "name=outsider_pub", "stage_id=1"})), log);
    CHECK(code != 0);
    CHECK_MESSAGE(read_file(log).find("permission denied on /tmp/roudi") != std::string::npos, read_file(log));
    CHECK(run(as(outsider_id, outsider_id, {"head", "-c", "1", std::string("/dev/shm/") + group_name}),
              dir + "/read.log") != 0);
    CHECK(run(as(outsider_id, outsider_id, {"head", "-c", "1", "/dev/shm/iceoryx_mgmt"}), dir + "/read-mgmt.log") != 0);
  }
}

TEST_CASE("a shm_group that does not exist is refused with advice before RouDi starts") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-security-missing").string();
  std::filesystem::create_directories(dir);
  try {
    Roudi::start(default_mempools(), dir, 10, "no-such-group-here");
    FAIL("RouDi started with a missing group");
  } catch (const std::exception& e) {
    CHECK(std::string(e.what()).find("groupadd no-such-group-here") != std::string::npos);
  }
  CHECK_FALSE(roudi_running());
}

}  // TEST_SUITE
