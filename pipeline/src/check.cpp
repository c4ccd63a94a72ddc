#include "myoflow/pipeline/check.hpp"

#include <unistd.h>

#include <filesystem>
#include <functional>
#include <set>
#include <sstream>
#include <tuple>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"

namespace myoflow::pipeline {
namespace {

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto t = line.find('\t', start);
    out.push_back(line.substr(start, t == std::string::npos ? std::string::npos : t - start));
    if (t == std::string::npos) return out;
    start = t + 1;
  }
}

std::string dash(const std::string& v) { return v == "-" ? std::string() : v; }

}  // namespace

const StageParam* StageInfo::param(const std::string& key) const noexcept {
  for (const auto& p : params)
    if (p.key == key) return &p;
  return nullptr;
}

std::string Diagnostic::text() const {
  if (place.line == 0) return fmt::format("{}: {}", place.file, message);
  return fmt::format("{}:{}:{}: {}", place.file, place.line, place.column, message);
}

StageInfo describe_stage(const std::string& executable) {
  const std::string out = fmt::format("{}/myoflow-describe-{}-{}.txt", std::filesystem::temp_directory_path().string(),
                                      getpid(), std::filesystem::path(executable).filename().string());
  runtime::ChildProcess::Options o;
  o.stdout_path = out;
  o.stderr_path = "/dev/null";
  auto p = runtime::ChildProcess::spawn({executable, "--describe"}, o);
  const auto code = p.wait(30);
  std::string text = code && *code == 0 ? runtime::read_file(out) : std::string();
  std::filesystem::remove(out);
  if (!code || *code != 0) throw Error(Exit::config, "{} --describe failed: is it a myoflow stage?", executable);
  return parse_description(text, executable);
}

StageInfo parse_description(const std::string& text, const std::string& executable) {
  StageInfo info;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) {
    const auto f = split_tabs(line);
    if (f.size() >= 3 && f[0] == "stage") {
      info.name = f[1];
      info.summary = f[2];
    } else if (f.size() == 9 && f[0] == "param") {
      runtime::ParamSpec s(f[1], dash(f[2]), f[8], f[3] == "1");
      s.port_direction = dash(f[4]);
      s.port_type = dash(f[5]);
      bool kind_known = false;
      for (auto k : {runtime::ParamKind::text, runtime::ParamKind::integer, runtime::ParamKind::real,
                     runtime::ParamKind::flag, runtime::ParamKind::choice})
        if (f[6] == runtime::kind_name(k)) s.kind = k, kind_known = true;
      if (!kind_known || (f[7] != "-" && !runtime::Range::parse(f[7], s.range)))
        throw Error(Exit::config, "{} --describe: parameter {} has kind '{}' and range '{}', which this tool does not "
                    "read: are the stage and the tool from one build?", executable, f[1], f[6], f[7]);
      info.params.push_back(std::move(s));
    } else if (f.size() == 4 && f[0] == "choice" && !info.params.empty() && info.params.back().key == f[1]) {
      info.params.back().choices.push_back({f[2], f[3]});
    } else if (!line.empty()) {
      throw Error(Exit::config, "{} --describe printed a line this tool does not read: '{}'", executable, line);
    }
  }
  if (info.name.empty()) throw Error(Exit::config, "{} --describe printed no stage description", executable);
  return info;
}

std::map<std::string, std::string> find_stages(const std::string& bin_dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(bin_dir)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("myoflow-", 0) != 0 || f.rfind("myoflow-bench-", 0) == 0 || f.rfind("myoflow-test-", 0) == 0 ||
        f == "myoflow-bundle")
      continue;
    out[f.substr(8)] = e.path().string();
  }
  return out;
}

namespace {

// The checks; describe(stage) gives the stage's description, or nullptr for an unknown stage.
CheckResult check_with(const Graph& given, const std::string& known,
                       const std::function<const StageInfo*(const std::string&)>& describe) {
  CheckResult r;
  auto error = [&](const Place& p, std::string m) { r.errors.push_back({p, std::move(m)}); };

  // Graph-wide folders. Whether they exist on this machine is the preflight's question (a graph
  // is often checked on another machine than the one that runs it); their form is checked here.
  for (const auto& [what, dir, at] : {std::tuple{"settings.log_dir", given.log_dir, given.log_dir_place},
                                      std::tuple{"settings.data_dir", given.data_dir, given.data_dir_place}}) {
    if (dir.empty()) continue;
    if (dir.find("${") != std::string::npos)
      error(at, fmt::format("{} is '{}'; it is a folder, with no substitution in it", what, dir));
    std::error_code ec;
    if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
      error(at, fmt::format("{} is '{}', which is a file, not a folder", what, dir));
  }
  // ${data_dir} in parameters.
  Graph g = given;
  for (auto& n : g.nodes)
    for (auto& p : n.params) {
      std::string problem;
      p.value = substitute(p.value, g.data_dir, problem);
      if (!problem.empty()) error(p.place, fmt::format("node '{}', parameter {}: {}", n.id, p.key, problem));
    }
  std::set<std::string> ids;
  for (const auto& n : g.nodes) {
    if (!ids.insert(n.id).second) error(n.place, fmt::format("node id '{}' is used twice", n.id));
    const StageInfo* described = describe(n.stage);
    if (described == nullptr) {
      error(n.place, fmt::format("node '{}': unknown stage '{}'; known stages: {}", n.id, n.stage, known));
      continue;
    }
    const StageInfo& info = *described;
    r.stages.emplace(n.id, info);
    for (const auto& p : n.params) {
      if (p.key == "name" || p.key == "stage_id") {
        error(p.place, fmt::format("node '{}': {} is set by the launcher from the graph; remove it", n.id, p.key));
      } else if (const StageParam* sp = info.param(p.key); sp == nullptr) {
        error(p.place, fmt::format("node '{}': stage '{}' has no parameter '{}' (see {} --help)", n.id, n.stage, p.key,
                                   info.name));
      } else if (const auto problem = runtime::value_problem(*sp, p.value); !problem.empty()) {
        error(p.place, fmt::format("node '{}': {}={} {}", n.id, p.key, p.value, problem));
      }
    }
    for (const auto& sp : info.params)
      if (sp.required && n.param(sp.key) == nullptr)
        error(n.place, fmt::format("node '{}': parameter '{}' is required ({})", n.id, sp.key, sp.description));
  }
  if (!r.errors.empty()) return r;

  // Ports: the value of a port parameter (or its default), its type, transport and overflow.
  struct Port {
    std::string node, port, topic, type, transport, overflow;
    int depth;
    Place place;
  };
  auto value = [](const Node& n, const StageInfo& info, const std::string& key) {
    if (const Param* p = n.param(key)) return p->value;
    const StageParam* sp = info.param(key);
    return sp != nullptr ? sp->default_value : std::string();
  };
  std::vector<Port> outs, ins;
  for (const auto& n : g.nodes) {
    const StageInfo& info = r.stages.at(n.id);
    for (const auto& sp : info.params) {
      if (sp.port_direction.empty()) continue;
      Port port{n.id, sp.key, value(n, info, sp.key), sp.port_type, value(n, info, sp.key + ".transport"),
                value(n, info, sp.key + ".overflow"), 16, n.param(sp.key) ? n.param(sp.key)->place : n.place};
      if (port.type.rfind('$', 0) == 0) port.type = value(n, info, port.type.substr(1));
      try {
        port.depth = std::stoi(value(n, info, sp.key + ".depth"));  // its kind and range are checked above
      } catch (...) {
        port.depth = 16;
      }
      if (port.transport == "dds" && port.overflow == "block")
        error(port.place, fmt::format("node '{}': {} uses overflow=block over dds, which Cyclone cannot honour over "
                                      "shared memory; use transport iox for a blocking edge",
                                      n.id, sp.key));
      if (port.topic.empty()) continue;  // an optional port, switched off
      (sp.port_direction == "out" ? outs : ins).push_back(port);
      r.ports.push_back({port.node, port.port, port.topic, port.type, port.transport, sp.port_direction == "in", port.depth});
    }
  }
  std::map<std::string, const Port*> producer;
  for (const auto& o : outs) {
    if (const auto it = producer.find(o.topic); it != producer.end())
      error(o.place, fmt::format("topic '{}' is produced by both '{}' ({}) and '{}' ({})", o.topic, it->second->node,
                                 it->second->port, o.node, o.port));
    else
      producer[o.topic] = &o;
  }
  for (const auto& i : ins) {
    const auto it = producer.find(i.topic);
    if (it == producer.end()) {
      // A model input may wait for an adaptation process that is not in this graph.
      if (i.type != "ModelUpdate")
        error(i.place, fmt::format("node '{}': input {} reads topic '{}', which no node produces", i.node, i.port, i.topic));
      continue;
    }
    const Port& o = *it->second;
    if (o.type != i.type)
      error(i.place, fmt::format("topic '{}': '{}' produces {} but '{}' reads {}", i.topic, o.node, o.type, i.node, i.type));
    if (o.transport != i.transport)
      error(i.place, fmt::format("topic '{}': '{}' publishes over {} but '{}' subscribes over {}", i.topic, o.node,
                                 o.transport, i.node, i.transport));
    if (o.transport == "iox" && (o.overflow == "block") != (i.overflow == "block"))
      error(i.place, fmt::format("topic '{}': '{}' has overflow={} but '{}' has overflow={}; iceoryx does not connect a "
                                 "blocking end to a dropping one",
                                 i.topic, o.node, o.overflow, i.node, i.overflow));
    r.edges.push_back({i.topic, i.type, i.transport, o.node, o.port, i.node, i.port});
  }

  // Across hosts only DDS carries data: iceoryx is shared memory on one machine.
  std::map<std::string, const Node*> by_id;
  for (const auto& n : g.nodes) by_id[n.id] = &n;
  for (const auto& i : ins) {
    const auto it = producer.find(i.topic);
    if (it == producer.end()) continue;
    const Node& from = *by_id.at(it->second->node);
    const Node& to = *by_id.at(i.node);
    if (from.host != to.host && i.transport == "iox")
      error(i.place, fmt::format("topic '{}' crosses from host '{}' ({}) to host '{}' ({}) over iox, which is shared "
                                 "memory on one machine; set {}.transport: dds on both ends",
                                 i.topic, from.host, from.id, to.host, to.id, i.port));
  }

  // Data edges must not form a cycle; model updates flowing back to infer are the one loop allowed.
  std::map<std::string, std::vector<std::string>> next;
  for (const auto& e : r.edges)
    if (e.type != "ModelUpdate") next[e.from_node].push_back(e.to_node);
  std::map<std::string, int> state;  // 0 new, 1 on the path, 2 done
  std::function<bool(const std::string&)> cyclic = [&](const std::string& v) {
    state[v] = 1;
    for (const auto& w : next[v])
      if (state[w] == 1 || (state[w] == 0 && cyclic(w))) return true;
    state[v] = 2;
    return false;
  };
  for (const auto& n : g.nodes)
    if (state[n.id] == 0 && cyclic(n.id)) {
      error(n.place, fmt::format("the data edges through node '{}' form a cycle (only ModelUpdate edges may loop back)", n.id));
      break;
    }
  return r;
}

}  // namespace

CheckResult checked_graph(const Graph& g, const std::string& bin_dir) {
  CheckResult checked = check_graph(g, bin_dir);
  if (!checked.ok()) {
    std::string all;
    for (const auto& d : checked.errors) all += "\n  " + d.text();
    throw Error(Exit::usage, "graph {} does not check:{}", g.file, all);
  }
  return checked;
}

CheckResult check_graph(const Graph& g, const std::string& bin_dir) {
  const auto available = find_stages(bin_dir);
  std::string known;
  for (const auto& [name, path] : available) known += (known.empty() ? "" : ", ") + name;
  std::map<std::string, StageInfo> described;  // by stage name: each stage asked once, only if a node uses it
  return check_with(g, known, [&](const std::string& stage) -> const StageInfo* {
    const auto it = available.find(stage);
    if (it == available.end()) return nullptr;
    if (!described.contains(stage)) described.emplace(stage, describe_stage(it->second));
    return &described.at(stage);
  });
}

CheckResult check_graph(const Graph& g, const std::map<std::string, StageInfo>& stages) {
  std::string known;
  for (const auto& [name, info] : stages) known += (known.empty() ? "" : ", ") + name;
  return check_with(g, known, [&](const std::string& stage) -> const StageInfo* {
    const auto it = stages.find(stage);
    return it == stages.end() ? nullptr : &it->second;
  });
}

std::string to_dot(const Graph& g, const CheckResult& checked) {
  std::string out = fmt::format("digraph \"{}\" {{\n  rankdir=LR;\n  node [shape=box, fontname=\"Helvetica\"];\n", g.name);
  for (const auto& n : g.nodes)
    out += fmt::format("  \"{}\" [label=\"{}\\n({}){}\"];\n", n.id, n.id, n.stage, n.host.empty() ? "" : "\\n@" + n.host);
  for (const auto& e : checked.edges)
    out += fmt::format("  \"{}\" -> \"{}\" [label=\"{} : {} ({})\"{}];\n", e.from_node, e.to_node, e.topic, e.type,
                       e.transport, e.type == "ModelUpdate" ? ", style=dashed" : "");
  return out + "}\n";
}

}  // namespace myoflow::pipeline
