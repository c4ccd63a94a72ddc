#include "myoflow/pipeline/graph.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <iterator>
#include <set>

#include "myoflow/runtime/error.hpp"

namespace myoflow::pipeline {
namespace {

Place place_of(const std::string& file, const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return {file, m.line + 1, m.column + 1};
}

[[noreturn]] void fail(const Place& p, const std::string& what) {
  throw Error(Exit::usage, "{}:{}:{}: {}", p.file, p.line, p.column, what);
}

std::string scalar(const std::string& file, const YAML::Node& n, const std::string& what) {
  if (!n.IsScalar()) fail(place_of(file, n), what + " must be a single value");
  return n.as<std::string>();
}

void only_keys(const std::string& file, const YAML::Node& map, const std::set<std::string>& allowed, const char* where) {
  for (const auto& kv : map) {
    // A key may itself be a mapping or a list in YAML (`? [a, b] : 1`): refused, not converted.
    const std::string k = scalar(file, kv.first, std::string("a key in ") + where);
    if (!allowed.contains(k)) {
      std::string known;
      for (const auto& a : allowed) known += (known.empty() ? "" : ", ") + a;
      fail(place_of(file, kv.first), fmt::format("unknown key '{}' in {}; known keys: {}", k, where, known));
    }
  }
}

// The integer settings whose range is all there is to check, in the file and on the command line.
struct IntSetting {
  const char* key;
  int low, high;
  int Graph::*field;
};
constexpr IntSetting int_settings[] = {{"roudi_priority", 0, 99, &Graph::roudi_priority},
                                       {"cpu_dma_latency_us", -1, 1'000'000, &Graph::cpu_dma_latency_us}};

}  // namespace

const Param* Node::param(const std::string& key) const noexcept {
  for (const auto& p : params)
    if (p.key == key) return &p;
  return nullptr;
}

Graph load_graph(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw Error(Exit::usage, "{}: cannot read the graph file", path);
  } catch (const YAML::ParserException& e) {
    throw Error(Exit::usage, "{}:{}:{}: YAML syntax error: {}", path, e.mark.line + 1, e.mark.column + 1, e.msg);
  }
  if (!root.IsMap()) throw Error(Exit::usage, "{}: a graph file is a mapping with graph, settings and nodes", path);
  only_keys(path, root, {"graph", "settings", "nodes"}, "the graph");
  Graph g;
  g.file = path;
  g.name = root["graph"] ? scalar(path, root["graph"], "graph") : path;
  if (const auto s = root["settings"]) {
    if (!s.IsMap()) fail(place_of(path, s), "settings must be a mapping");
    only_keys(path, s,
              {"roudi", "dds_domain", "hosts", "log_dir", "data_dir", "shm_group", "roudi_priority", "cpu_dma_latency_us"},
              "settings");
    for (const IntSetting& is : int_settings) {
      const auto v = s[is.key];
      if (!v) continue;
      int x = is.low - 1;
      try {
        x = v.as<int>();
      } catch (const YAML::Exception&) {
      }
      if (x < is.low || x > is.high)
        fail(place_of(path, v), fmt::format("settings.{} must be a number {}..{}", is.key, is.low, is.high));
      g.*is.field = x;
    }
    if (s["shm_group"]) {
      g.shm_group = scalar(path, s["shm_group"], "settings.shm_group");
      if (g.shm_group.empty() || g.shm_group.find_first_of(" \t\"'") != std::string::npos)
        fail(place_of(path, s["shm_group"]), "settings.shm_group is a group name, e.g. myoflow");
    }
    for (const char* key : {"log_dir", "data_dir"}) {
      const auto v = s[key];
      if (!v) continue;
      const std::string what = std::string("settings.") + key;
      std::string dir = scalar(path, v, what);
      if (dir.empty()) fail(place_of(path, v), what + " is empty; give a folder, or leave the key out");
      (std::string(key) == "log_dir" ? g.log_dir : g.data_dir) = dir;
      (std::string(key) == "log_dir" ? g.log_dir_place : g.data_dir_place) = place_of(path, v);
    }
    if (const auto h = s["hosts"]) {
      if (!h.IsMap() || h.size() == 0)
        fail(place_of(path, h), "settings.hosts must be a mapping of host name: address, e.g. { armband: 10.0.0.1 }");
      for (const auto& kv : h) {
        const std::string name = scalar(path, kv.first, "a host name in settings.hosts");
        g.hosts[name] = {scalar(path, kv.second, "the address of host " + name), place_of(path, kv.first)};
      }
    }
    if (s["roudi"]) {
      g.roudi = scalar(path, s["roudi"], "settings.roudi");
      if (g.roudi != "auto" && g.roudi != "external")
        fail(place_of(path, s["roudi"]), "settings.roudi is '" + g.roudi + "'; it is auto or external");
    }
    if (s["dds_domain"]) {
      std::uint32_t d = 231;
      try {
        d = s["dds_domain"].as<std::uint32_t>();
      } catch (const YAML::Exception&) {
      }
      if (d > 230) fail(place_of(path, s["dds_domain"]), "settings.dds_domain must be a number 0..230");
      g.dds_domain = d;
    }
  }
  const auto nodes = root["nodes"];
  if (!nodes || !nodes.IsSequence() || nodes.size() == 0)
    throw Error(Exit::usage, "{}: a graph needs a list of nodes", path);
  for (const auto& n : nodes) {
    const Place at = place_of(path, n);
    if (!n.IsMap()) fail(at, "a node is a mapping with id, stage and params");
    only_keys(path, n, {"id", "stage", "params", "respawn", "required", "host"}, "a node");
    Node node;
    node.place = at;
    if (!n["id"]) fail(at, "a node needs an id");
    if (!n["stage"]) fail(at, "a node needs a stage");
    node.id = scalar(path, n["id"], "id");
    if (node.id == "settings")
      fail(place_of(path, n["id"]), "a node cannot be called 'settings': settings.<key>=value overrides a graph setting");
    node.stage = scalar(path, n["stage"], "stage");
    if (n["respawn"]) {
      node.respawn = scalar(path, n["respawn"], "respawn");
      if (node.respawn != "never" && node.respawn != "on-failure")
        fail(place_of(path, n["respawn"]), "respawn is '" + node.respawn + "'; it is never or on-failure");
    }
    if (n["host"]) {
      node.host = scalar(path, n["host"], "host");
      if (g.hosts.find(node.host) == g.hosts.end()) {
        std::string known;
        for (const auto& [name, h] : g.hosts) known += (known.empty() ? "" : ", ") + name;
        fail(place_of(path, n["host"]),
             g.hosts.empty() ? "host '" + node.host + "' is not declared: list the graph's hosts in settings.hosts"
                             : "host '" + node.host + "' is not in settings.hosts (" + known + ")");
      }
    } else if (!g.hosts.empty()) {
      fail(at, "node '" + node.id + "' has no host, but the graph declares settings.hosts: say which host runs it");
    }
    if (n["required"]) {
      try {
        node.required = n["required"].as<bool>();
      } catch (const YAML::Exception&) {
        fail(place_of(path, n["required"]), "required is true or false");
      }
    }
    if (const auto params = n["params"]) {
      if (!params.IsMap()) fail(place_of(path, params), "params must be a mapping of key: value");
      for (const auto& kv : params) {
        const std::string key = scalar(path, kv.first, "a parameter name");
        node.params.push_back({key, scalar(path, kv.second, "parameter " + key), place_of(path, kv.first)});
      }
    }
    g.nodes.push_back(std::move(node));
  }
  return g;
}

void apply_overrides(Graph& g, const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) {
    const auto dot = o.find('.'), eq = o.find('=');
    if (dot == std::string::npos || eq == std::string::npos || dot > eq || dot == 0)
      throw Error(Exit::usage, "override '{}' is not of the form node.key=value", o);
    const std::string id = o.substr(0, dot), key = o.substr(dot + 1, eq - dot - 1), value = o.substr(eq + 1);
    if (id == "settings") {
      const Place cli{"command line", 0, 0};
      if (key == "log_dir" || key == "data_dir") {
        if (value.empty()) throw Error(Exit::usage, "override '{}': settings.{} needs a folder", o, key);
        (key == "log_dir" ? g.log_dir : g.data_dir) = value;
        (key == "log_dir" ? g.log_dir_place : g.data_dir_place) = cli;
      } else if (key == "roudi") {
        if (value != "auto" && value != "external")
          throw Error(Exit::usage, "override '{}': settings.roudi is auto or external", o);
        g.roudi = value;
      } else if (key == "dds_domain") {
        std::uint32_t d = 0;
        const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), d);
        if (ec != std::errc{} || end != value.data() + value.size() || d > 230)
          throw Error(Exit::usage, "override '{}': settings.dds_domain is a number 0..230", o);
        g.dds_domain = d;
      } else if (const auto is = std::find_if(std::begin(int_settings), std::end(int_settings),
                                              [&](const IntSetting& i) { return key == i.key; });
                 is != std::end(int_settings)) {
        int x = 0;
        const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), x);
        if (ec != std::errc{} || end != value.data() + value.size() || x < is->low || x > is->high)
          throw Error(Exit::usage, "override '{}': settings.{} is a number {}..{}", o, key, is->low, is->high);
        g.*is->field = x;
      } else {
        throw Error(Exit::usage,
                    "override '{}': settings.{} cannot be set from the command line (roudi, dds_domain, log_dir, "
                    "data_dir, roudi_priority, cpu_dma_latency_us can)",
                    o, key);
      }
      continue;
    }
    Node* node = nullptr;
    for (auto& n : g.nodes)
      if (n.id == id) node = &n;
    if (node == nullptr) throw Error(Exit::usage, "override '{}': the graph has no node '{}'", o, id);
    bool set = false;
    for (auto& p : node->params)
      if (p.key == key) {
        p.value = value;
        p.place = {"command line", 0, 0};
        set = true;
      }
    if (!set) node->params.push_back({key, value, {"command line", 0, 0}});
  }
}

std::string substitute(const std::string& value, const std::string& data_dir, std::string& problem) {
  static const std::string name = "${data_dir}";
  std::string out;
  std::size_t at = 0;
  for (;;) {
    const auto start = value.find("${", at);
    if (start == std::string::npos) break;
    if (value.compare(start, name.size(), name) != 0) {
      const auto end = value.find('}', start);
      problem = fmt::format("'{}' is not a substitution myoflow knows; the only one is ${{data_dir}} (settings.data_dir)",
                            end == std::string::npos ? value.substr(start) : value.substr(start, end - start + 1));
      return value;
    }
    if (data_dir.empty()) {
      problem = "${data_dir} names settings.data_dir, which the graph does not set (set it in settings, or on the "
                "command line as settings.data_dir=<folder>)";
      return value;
    }
    out += value.substr(at, start - at) + data_dir;
    at = start + name.size();
  }
  return out + value.substr(at);
}

Graph substituted(const Graph& g) {
  Graph out = g;
  for (auto& n : out.nodes)
    for (auto& p : n.params) {
      std::string problem;
      p.value = substitute(p.value, g.data_dir, problem);
      if (!problem.empty()) {
        if (p.place.line == 0) throw Error(Exit::usage, "{}: node '{}', parameter {}: {}", p.place.file, n.id, p.key, problem);
        fail(p.place, fmt::format("node '{}', parameter {}: {}", n.id, p.key, problem));
      }
    }
  return out;
}

}  // namespace myoflow::pipeline
