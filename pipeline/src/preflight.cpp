#include "myoflow/pipeline/preflight.hpp"

#include <grp.h>

#include <signal.h>
#include <unistd.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <fmt/ranges.h>

#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::pipeline {
namespace {

constexpr std::uint64_t round_up_8(std::uint64_t n) { return (n + 7) / 8 * 8; }
constexpr std::uint32_t loans_per_writer = 8;  // iceoryx 2.0.3: chunks a publisher holds at once

std::string mib(std::uint64_t bytes) { return fmt::format("{:.1f} MiB", static_cast<double>(bytes) / (1024.0 * 1024.0)); }

std::optional<std::uint64_t> env_number(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return std::nullopt;
  std::uint64_t n = 0;
  const std::string_view s(v);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), n);
  if (ec != std::errc{} || end != s.data() + s.size())
    throw Error(Exit::usage, "{}={} is not a number of bytes", name, v);
  return n;
}

bool alive(pid_t pid) { return pid > 0 && (::kill(pid, 0) == 0 || errno == EPERM); }

// A running iox-roudi visible in /proc: its pid and command line.
struct RoudiProcess {
  pid_t pid = -1;
  std::vector<std::string> argv;
};
std::optional<RoudiProcess> find_roudi_process() {
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    try {
      if (runtime::read_file(e.path().string() + "/comm").rfind("iox-roudi", 0) != 0) continue;
      const std::string cmdline = runtime::read_file(e.path().string() + "/cmdline");
      RoudiProcess r;
      r.pid = std::stoi(name);
      std::size_t start = 0;
      while (start < cmdline.size()) {
        const auto end = cmdline.find('\0', start);
        r.argv.push_back(cmdline.substr(start, end == std::string::npos ? std::string::npos : end - start));
        if (end == std::string::npos) break;
        start = end + 1;
      }
      return r;
    } catch (...) {
      continue;  // gone meanwhile
    }
  }
  return std::nullopt;
}

// iox-roudi's built-in configuration, used when it is started without -c and without
// /etc/iceoryx/roudi_config.toml (iceoryx 2.0.3).
const std::vector<runtime::Mempool> builtin_roudi_pools = {{128, 10000},   {1024, 5000},   {16384, 1000}, {131072, 200},
                                                           {524288, 50},   {1048576, 30},  {4194304, 10}};

std::string xml_attr_or(const std::string& xml, const std::regex& re) {
  std::smatch m;
  return std::regex_search(xml, m, re) ? m[1].str() : std::string();
}

}  // namespace

std::vector<PortUse> local_shm_ports(const Graph& g, const CheckResult& c, const std::string& host, bool dds_shm) {
  std::map<std::string, std::string> host_of;
  for (const auto& n : g.nodes) host_of[n.id] = n.host;
  std::vector<PortUse> out;
  for (const auto& p : c.ports) {
    if (g.multi_host() && host_of[p.node] != host) continue;
    if (p.transport == "iox" || (p.transport == "dds" && dds_shm)) out.push_back(p);
  }
  return out;
}

std::uint64_t chunk_bytes(const std::string& type, const std::string& transport) {
  std::uint64_t size = 0;
  msg::for_each_topic_type([&]<class T>() {
    if (type == msg::TypeTraits<T>::name) size = sizeof(T);
  });
  if (size == 0) throw Error(Exit::software, "no topic type '{}' in the schemas", type);
  return round_up_8(transport == "dds" ? size + runtime::cyclone_shm_overhead_bytes : size);
}

std::vector<runtime::Mempool> graph_mempools(const Graph& g, const CheckResult& c, const std::string& host, bool dds_shm) {
  std::map<std::uint64_t, std::uint64_t> chunks;  // chunk size -> chunks in flight at most
  std::map<std::string, bool> produced;
  for (const auto& p : c.ports)
    if (!p.input) produced[p.topic] = true;
  for (const auto& p : local_shm_ports(g, c, host, dds_shm)) {
    std::uint64_t n = p.input ? static_cast<std::uint64_t>(p.depth) + 4 : loans_per_writer;
    if (p.input && !produced[p.topic]) n += loans_per_writer;  // a writer outside the graph (model publish)
    chunks[chunk_bytes(p.type, p.transport)] += n;
  }
  // StageStats: every local node publishes (loans + history 1); every sink and the launcher's
  // monitor read with a queue of 64.
  std::uint64_t nodes = 0, readers = 1;
  for (const auto& n : g.nodes)
    if (!g.multi_host() || n.host == host) {
      ++nodes;
      if (n.stage == "sink") ++readers;
    }
  chunks[chunk_bytes("StageStats", "iox")] += nodes * (loans_per_writer + 1) + readers * 68;
  // The web monitor reads every Prediction and LoopEvent topic with a queue of 64 as well; the
  // adapt stage keeps its last 16 LoopEvents for a monitor that attaches later.
  for (const auto& p : local_shm_ports(g, c, host, dds_shm))
    if (!p.input && (p.type == "Prediction" || p.type == "LoopEvent"))
      chunks[chunk_bytes(p.type, p.transport)] += p.type == "LoopEvent" ? 68 + 16 : 68;
  std::vector<runtime::Mempool> pools;
  for (const auto& [size, n] : chunks)
    pools.push_back({size, static_cast<std::uint32_t>(std::clamp<std::uint64_t>(2 * n, 32, 100000))});
  return pools;  // std::map: ascending sizes, each a multiple of 8, as RouDi requires
}

std::vector<runtime::Mempool> parse_roudi_toml(const std::string& text) {
  std::vector<runtime::Mempool> pools;
  std::stringstream ss(text);
  bool in_pool = false;
  runtime::Mempool cur{0, 0};
  auto flush = [&] {
    if (in_pool && cur.size > 0) pools.push_back(cur);
    cur = {0, 0};
  };
  static const std::regex kv(R"(^\s*(size|count)\s*=\s*([0-9]+)\s*(#.*)?$)");
  for (std::string line; std::getline(ss, line);) {
    if (line.find("[[segment.mempool]]") != std::string::npos) {
      flush();
      in_pool = true;
      continue;
    }
    if (line.find('[') != std::string::npos && line.find("[[segment.mempool]]") == std::string::npos) {
      flush();
      in_pool = false;
      continue;
    }
    std::smatch m;
    if (in_pool && std::regex_match(line, m, kv)) {
      if (m[1] == "size")
        cur.size = std::stoull(m[2].str());
      else
        cur.count = static_cast<std::uint32_t>(std::stoul(m[2].str()));
    }
  }
  flush();
  std::sort(pools.begin(), pools.end(), [](const auto& a, const auto& b) { return a.size < b.size; });
  return pools;
}

DdsConfigInfo dds_config_in_effect() {
  DdsConfigInfo d;
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || *uri == '\0') {
    d.source = "CYCLONEDDS_URI unset: myoflow's built-in loopback-only configuration (as deploy/cyclonedds-shm.xml)";
    d.xml = std::string(runtime::dds_config_xml(runtime::DdsConfig::shm));
  } else {
    std::string u = uri;
    if (const auto comma = u.find(','); comma != std::string::npos && u.rfind('<', 0) != 0) u = u.substr(0, comma);
    if (u.rfind("file://", 0) == 0 || (u.rfind('<', 0) != 0 && u.find('<') == std::string::npos)) {
      d.file = u.rfind("file://", 0) == 0 ? u.substr(7) : u;
      d.source = "CYCLONEDDS_URI=file://" + d.file;
      std::ifstream in(d.file);
      if (!in) {
        d.readable = false;
        return d;
      }
      std::stringstream ss;
      ss << in.rdbuf();
      d.xml = ss.str();
    } else {
      d.source = "CYCLONEDDS_URI (inline XML)";
      d.xml = u;
    }
  }
  // Cyclone expands ${VAR} and ${VAR:-default} in its configuration; do the same here.
  static const std::regex var(R"(\$\{([A-Za-z_][A-Za-z0-9_]*)(:-([^}]*))?\})");
  std::string expanded;
  auto it = std::sregex_iterator(d.xml.begin(), d.xml.end(), var);
  std::size_t last = 0;
  for (; it != std::sregex_iterator(); ++it) {
    const auto& m = *it;
    expanded += d.xml.substr(last, static_cast<std::size_t>(m.position(0)) - last);
    const char* v = std::getenv(m[1].str().c_str());
    expanded += v != nullptr && *v != '\0' ? std::string(v) : m[3].str();
    last = static_cast<std::size_t>(m.position(0) + m.length(0));
  }
  const std::string xml = expanded + d.xml.substr(last);
  // Interfaces: loopback only when every selected interface is lo / 127.x.
  static const std::regex iface(R"(<NetworkInterface\b([^>]*)>)");
  static const std::regex name_attr(R"x(\bname\s*=\s*"([^"]*)")x"), addr_attr(R"x(\baddress\s*=\s*"([^"]*)")x");
  bool any = false, all_lo = true;
  for (auto i = std::sregex_iterator(xml.begin(), xml.end(), iface); i != std::sregex_iterator(); ++i) {
    any = true;
    const std::string attrs = (*i)[1].str();
    const std::string n = xml_attr_or(attrs, name_attr), a = xml_attr_or(attrs, addr_attr);
    if (!(n == "lo" || a.rfind("127.", 0) == 0)) all_lo = false;
  }
  // The 0.9 form: <NetworkInterfaceAddress>lo</NetworkInterfaceAddress>.
  static const std::regex old_iface(R"(<NetworkInterfaceAddress>\s*([^<\s]*)\s*</NetworkInterfaceAddress>)");
  for (auto i = std::sregex_iterator(xml.begin(), xml.end(), old_iface); i != std::sregex_iterator(); ++i) {
    any = true;
    const std::string v = (*i)[1].str();
    if (!(v == "lo" || v.rfind("127.", 0) == 0)) all_lo = false;
  }
  d.loopback_only = any && all_lo;
  const auto shm = xml.find("<SharedMemory>");
  if (shm != std::string::npos) {
    const auto end = xml.find("</SharedMemory>", shm);
    const auto enable = xml.find("<Enable>true</Enable>", shm);
    d.shared_memory = enable != std::string::npos && enable < end;
  }
  d.multicast = xml.find("<AllowMulticast>false</AllowMulticast>") == std::string::npos;
  static const std::regex peer(R"x(<Peer\b[^>]*\baddress\s*=\s*"([^"]*)")x");
  for (auto i = std::sregex_iterator(xml.begin(), xml.end(), peer); i != std::sregex_iterator(); ++i)
    d.peers.push_back((*i)[1].str());
  d.xml = xml;
  return d;
}

std::uint64_t shm_free_bytes() {
  if (const auto n = env_number("MYOFLOW_SHM_FREE_BYTES")) return *n;
  const char* dir = std::getenv("MYOFLOW_SHM_DIR");
  const std::string path = dir != nullptr && *dir != '\0' ? dir : "/dev/shm";
  struct statvfs s {};
  if (statvfs(path.c_str(), &s) != 0)
    throw Error(Exit::unavailable, "{}: cannot measure its free space ({}); iceoryx needs a tmpfs there", path,
                std::strerror(errno));
  return static_cast<std::uint64_t>(s.f_bavail) * s.f_frsize;
}

std::vector<std::string> remove_stale_iceoryx_files(const std::string& tmp_dir) {
  std::vector<std::string> removed;
  // myoflow_<node>_<pid> (our runtime names) and iceoryx_rt_<pid>_<ns> (Cyclone's), plus .lock.
  static const std::regex ours(R"(^myoflow_.*_([0-9]+)(\.lock)?$)"), cyclone(R"(^iceoryx_rt_([0-9]+)_[0-9]+(\.lock)?$)");
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(tmp_dir, ec)) {
    const std::string f = e.path().filename().string();
    std::smatch m;
    if (!std::regex_match(f, m, ours) && !std::regex_match(f, m, cyclone)) continue;
    if (e.is_directory(ec)) continue;
    if (alive(static_cast<pid_t>(std::stol(m[1].str())))) continue;
    if (std::filesystem::remove(e.path(), ec)) removed.push_back(e.path().string());
  }
  return removed;
}

std::vector<std::string> remove_stale_roudi_files(const std::string& shm_dir, const std::string& tmp_dir) {
  std::vector<std::string> removed;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc", ec)) {  // a RouDi still starting or stopping
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream comm(e.path() / "comm"), stat(e.path() / "stat");
    std::string name, line;
    if (!std::getline(comm, name) || name != "iox-roudi" || !std::getline(stat, line)) continue;
    const auto close = line.rfind(')');
    if (close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z') continue;  // dead, not reaped
    return removed;
  }
  std::vector<std::string> paths = {shm_dir + "/iceoryx_mgmt", tmp_dir + "/roudi", tmp_dir + "/roudi.lock",
                                    tmp_dir + "/iox-unique-roudi.lock"};
  if (const group* gr = getgrgid(getegid()); gr != nullptr) paths.push_back(shm_dir + "/" + gr->gr_name);
  for (const auto& p : paths)
    if (std::filesystem::remove(p, ec)) removed.push_back(p);
  return removed;
}

PreflightResult preflight(const PreflightInput& in) {
  const Graph& g = *in.graph;
  const CheckResult& c = *in.checked;
  PreflightResult r;

  // ---- the graph's folders on this machine ----------------------------------------------------
  namespace fs = std::filesystem;
  auto where = [](const Place& p) {
    return p.line == 0 ? p.file : fmt::format("{}:{}:{}", p.file, p.line, p.column);
  };
  std::error_code ec;
  if (!g.data_dir.empty()) {
    if (!fs::is_directory(g.data_dir, ec))
      r.errors.push_back(fmt::format("data: settings.data_dir '{}' ({}) is not a folder here ({}); the parameters that "
                                     "name ${{data_dir}} would not find their files. Create it (with the model and "
                                     "source files the graph's comment names), or point settings.data_dir=<folder> at it",
                                     g.data_dir, where(g.data_dir_place), fs::absolute(g.data_dir, ec).string()));
    else
      r.notes.push_back(fmt::format("data: ${{data_dir}} is {}", g.data_dir));
  }
  if (!g.log_dir.empty()) {
    fs::path p = fs::absolute(g.log_dir, ec);
    while (!p.empty() && !fs::exists(p, ec) && p != p.root_path()) p = p.parent_path();
    if (!fs::is_directory(p, ec) || ::access(p.c_str(), W_OK | X_OK) != 0)
      r.errors.push_back(fmt::format("logs: settings.log_dir '{}' ({}) cannot be {} here: {} is not a folder this user "
                                     "may write in. Give another folder (settings.log_dir=<folder> on the command line)",
                                     g.log_dir, where(g.log_dir_place),
                                     fs::exists(g.log_dir, ec) ? "written" : "created", p.string()));
    else
      r.notes.push_back(fmt::format("logs: the nodes' logs go to {}", g.log_dir));
  }

  // ---- the DDS configuration in effect --------------------------------------------------------
  const DdsConfigInfo dds = dds_config_in_effect();
  bool has_dds_edge = false, crosses_hosts = false;
  std::map<std::string, std::string> host_of;
  for (const auto& n : g.nodes) host_of[n.id] = n.host;
  for (const auto& e : c.edges) {
    const bool local = !g.multi_host() || host_of[e.from_node] == in.host || host_of[e.to_node] == in.host;
    if (e.transport == "dds" && local) has_dds_edge = true;
    if (host_of[e.from_node] != host_of[e.to_node] && local) crosses_hosts = true;
  }
  if (!dds.readable) {
    r.errors.push_back(fmt::format("DDS: {} names a file that cannot be read. Point CYCLONEDDS_URI at a readable "
                                   "Cyclone DDS XML file (deploy/cyclonedds-shm.xml for one host), or unset it to use "
                                   "myoflow's loopback-only default",
                                   dds.source));
  } else {
    r.notes.push_back(fmt::format("DDS: {}; {}; shared memory {}{}", dds.source,
                                  dds.loopback_only ? "loopback only" : "NOT loopback-only: DDS traffic leaves this host",
                                  dds.shared_memory ? "on" : "off",
                                  dds.multicast ? "" : fmt::format("; unicast discovery, peers {}", fmt::join(dds.peers, " "))));
    if (crosses_hosts && dds.loopback_only)
      r.errors.push_back(fmt::format(
          "DDS: graph {} has edges between hosts, but the DDS configuration in effect ({}) only uses the loopback "
          "interface, so the other host is never discovered. Set CYCLONEDDS_URI=file:///etc/myoflow/cyclonedds-multihost.xml "
          "(from deploy/cyclonedds-multihost.xml) naming this host's interface and the other hosts as peers",
          g.file, dds.source));
    if (crosses_hosts && !dds.multicast)
      for (const auto& [name, h] : g.hosts)
        if (name != in.host && std::find(dds.peers.begin(), dds.peers.end(), h.address) == dds.peers.end())
          r.errors.push_back(fmt::format("DDS: host '{}' ({}, {}:{}) is not among the unicast peers of the DDS "
                                         "configuration in effect ({}; peers: {}), so its nodes are never discovered. "
                                         "Add <Peer address=\"{}\"/> under <Discovery><Peers>",
                                         name, h.address, h.place.file, h.place.line, dds.source,
                                         dds.peers.empty() ? "none" : fmt::format("{}", fmt::join(dds.peers, " ")),
                                         h.address));
    if (!crosses_hosts && !dds.loopback_only)
      r.warnings.push_back(fmt::format("DDS: the configuration in effect ({}) is not pinned to the loopback interface: "
                                       "discovery and data may go out on the network. For one host use "
                                       "deploy/cyclonedds-shm.xml",
                                       dds.source));
    if (has_dds_edge && !dds.shared_memory)
      r.notes.push_back("DDS: shared memory is off, so this graph's dds edges copy through UDP");
  }

  // ---- RouDi and its pools --------------------------------------------------------------------
  const bool dds_shm = dds.readable && dds.shared_memory;
  r.pools = graph_mempools(g, c, in.host, dds_shm);
  // The largest chunk each local port needs, by the topic that needs it.
  std::uint64_t need_max = 0;
  std::string need_what;
  for (const auto& p : local_shm_ports(g, c, in.host, dds_shm)) {
    const auto b = chunk_bytes(p.type, p.transport);
    if (b > need_max) {
      need_max = b;
      need_what = fmt::format("topic '{}' ({} over {}, node '{}')", p.topic, p.type, p.transport, p.node);
    }
  }
  if (in.roudi_running) {
    std::vector<runtime::Mempool> theirs;
    std::string config;
    if (const auto env = env_number("MYOFLOW_IOX_MAX_CHUNK_BYTES")) {
      theirs = {{*env, 0}};
      config = fmt::format("MYOFLOW_IOX_MAX_CHUNK_BYTES={}", *env);
    } else if (const auto p = find_roudi_process()) {
      std::string file;
      for (std::size_t i = 1; i + 1 < p->argv.size(); ++i)
        if (p->argv[i] == "-c" || p->argv[i] == "--config-file") file = p->argv[i + 1];
      if (file.empty() && std::filesystem::exists("/etc/iceoryx/roudi_config.toml")) file = "/etc/iceoryx/roudi_config.toml";
      if (file.empty()) {
        theirs = builtin_roudi_pools;
        config = fmt::format("pid {}, iox-roudi's built-in pools", p->pid);
      } else {
        try {
          theirs = parse_roudi_toml(runtime::read_file(file));
          config = fmt::format("pid {}, {}", p->pid, file);
        } catch (...) {
          config = fmt::format("pid {}, {} (unreadable)", p->pid, file);
        }
      }
    }
    if (theirs.empty()) {
      r.warnings.push_back(
          "RouDi: one is already running but its pools cannot be checked (its process is not visible here, or its "
          "configuration file cannot be read). Nodes check every loan against MYOFLOW_IOX_MAX_CHUNK_BYTES if set; set it "
          "to that RouDi's largest chunk size, or stop it and let myoflow launch start one sized from the graph");
    } else {
      r.external_max_chunk = theirs.back().size;
      r.notes.push_back(fmt::format("RouDi: using the one already running ({}): {} pools, largest chunk {} B", config,
                                    theirs.size(), theirs.back().size));
      if (need_max > theirs.back().size)
        r.errors.push_back(fmt::format(
            "RouDi: the running RouDi ({}) has no chunk large enough for {}: it needs {} B, the largest pool has {} B. "
            "Stop that RouDi and let `myoflow launch` start one sized from the graph, or restart it with "
            "`myoflow roudi-config > roudi.toml && iox-roudi -c roudi.toml`",
            config, need_what, need_max, theirs.back().size));
      for (const auto& want : r.pools) {
        std::uint64_t have = 0;
        for (const auto& p : theirs)
          if (p.size >= want.size && p.count > 0) have += p.count;
        if (theirs.front().count > 0 && have < want.count / 2)
          r.warnings.push_back(fmt::format("RouDi: the running RouDi ({}) offers {} chunks of {} B or more; this graph may "
                                           "hold up to {} at once, so loans can be refused (counted as drops)",
                                           config, have, want.size, want.count / 2));
      }
    }
  } else if (g.roudi == "external") {
    r.errors.push_back(fmt::format("RouDi: graph {} says settings.roudi: external, but no RouDi runs (nothing answers on "
                                   "/tmp/roudi). Start it (systemctl start myoflow-roudi, or iox-roudi -c "
                                   "deploy/roudi.toml), or set settings.roudi: auto",
                                   g.file));
  } else {
    const std::uint64_t need = runtime::shm_bytes(r.pools);
    const std::uint64_t free = shm_free_bytes();
    const char* dir_env = std::getenv("MYOFLOW_SHM_DIR");
    const std::string dir = dir_env != nullptr && *dir_env != '\0' ? dir_env : "/dev/shm";
    std::string pools;
    for (const auto& p : r.pools) pools += fmt::format("{}{}x{} B", pools.empty() ? "" : ", ", p.count, p.size);
    r.notes.push_back(fmt::format("RouDi: none running; starting one with pools sized from the graph ({}): {} of {} ({} free)",
                                  pools, mib(need), dir, mib(free)));
    if (free < need)
      r.errors.push_back(fmt::format(
          "/dev/shm: RouDi needs {} ({} for iceoryx's management segment plus {} of pools for this graph) but {} has only "
          "{} free{}. Remove stale segments (with no RouDi running: rm /dev/shm/iceoryx_mgmt /dev/shm/$(id -gn)), enlarge "
          "it (mount -o remount,size=1g /dev/shm; in Docker run --shm-size=1g), or lower edge depths",
          mib(need), mib(runtime::shm_bytes({})), mib(need - runtime::shm_bytes({})), dir, mib(free),
          std::getenv("MYOFLOW_SHM_FREE_BYTES") != nullptr ? " (MYOFLOW_SHM_FREE_BYTES says so)" : ""));
  }
  return r;
}

}  // namespace myoflow::pipeline
