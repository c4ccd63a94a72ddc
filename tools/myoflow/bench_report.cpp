#include "bench_report.hpp"

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/text.hpp"
#include "commands.hpp"
#include "myoflow/runtime/process.hpp"

namespace myoflow::tool {
using namespace runtime;

std::string shell_join(int argc, const char* const* argv) {
  std::string out;
  for (int i = 0; i < argc; ++i) {
    std::string w = argv[i];
    const bool plain = !w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"
                                                         "-_./=:,+@%") == std::string::npos;
    if (!plain) {
      std::string q = "'";
      for (const char c : w) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      w = q + "'";
    }
    out += (i ? " " : "") + w;
  }
  return out;
}

std::string machine_summary(const std::string& work, const std::string& command, const std::string& checkout_path,
                            std::string& cpu_line) {
  std::string out = "# The machine and the command behind these results\n\n";
  out += "command: " + command + "\n";
  char cwd[4096] = {};
  if (getcwd(cwd, sizeof cwd - 1) != nullptr) out += std::string("working directory: ") + cwd + "\n";
  out += "date: " + runtime::utc_now_iso8601() + "\n";
  utsname u{};
  if (uname(&u) == 0)
    out += fmt::format("uname: {} {} {} {} {}\n", u.sysname, u.nodename, u.release, u.version, u.machine);
  {  // the commit of the checkout that path is in, if it is in one
    const auto abs = std::filesystem::absolute(checkout_path);
    const std::string dir = (std::filesystem::is_directory(abs) ? abs : abs.parent_path()).string();
    ChildProcess::Options po;
    po.stdout_path = work + "/git.txt";
    po.stderr_path = work + "/git.log";
    try {
      auto p = ChildProcess::spawn({"git", "-C", dir, "describe", "--always", "--dirty", "--abbrev=12"}, po);
      if (const auto code = p.wait(10); code && *code == 0) out += "commit: " + read_file(po.stdout_path);
    } catch (const Error&) {
    }
  }
  std::ifstream mem("/proc/meminfo");
  for (std::string line; std::getline(mem, line);)
    if (line.rfind("MemTotal:", 0) == 0) out += "memory: " + line.substr(9).erase(0, line.substr(9).find_first_not_of(' ')) + "\n";
  std::ifstream load("/proc/loadavg");
  std::string la;
  std::getline(load, la);
  out += "load average at the end (1, 5, 15 min): " + la.substr(0, la.find(' ', la.find(' ', la.find(' ') + 1) + 1)) + "\n";
  out += "\n## lscpu\n\n";
  ChildProcess::Options po;
  po.stdout_path = work + "/lscpu.txt";
  po.stderr_path = work + "/lscpu.log";
  try {
    auto p = ChildProcess::spawn({"lscpu"}, po);
    if (const auto code = p.wait(10); code && *code == 0) {
      const std::string text = read_file(po.stdout_path);
      out += text;
      std::istringstream lines(text);
      std::string model, cpus;
      for (std::string line; std::getline(lines, line);) {
        auto value = [&] { return line.substr(line.find(':') + 1).erase(0, line.substr(line.find(':') + 1).find_first_not_of(' ')); };
        if (line.rfind("Model name:", 0) == 0) model = value();
        if (line.rfind("CPU(s):", 0) == 0) cpus = value();
      }
      cpu_line = fmt::format("{}, {} CPUs", model.empty() ? "unknown CPU" : model, cpus.empty() ? "?" : cpus);
    } else {
      out += "(lscpu failed)\n";
    }
  } catch (const Error&) {
    out += "(lscpu not found)\n";
  }
  if (cpu_line.empty()) cpu_line = fmt::format("{} CPUs", sysconf(_SC_NPROCESSORS_ONLN));
  return out;
}

std::string results_dir(const std::string& requested) {
  std::filesystem::create_directories(requested);
  return std::filesystem::absolute(requested).string();
}

std::string machine_summary(const std::string& command, std::string& cpu_line) {
  const std::string work = make_work_dir("", "myoflow-machine");
  std::string out = machine_summary(work, command, MYOFLOW_SOURCE_DIR, cpu_line);
  std::error_code ec;
  std::filesystem::remove_all(work, ec);
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

std::string median_range(const std::vector<double>& v) {
  if (v.empty()) return {};
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return fmt::format("**{:.2f}** ({:.2f}–{:.2f})", median(v), *lo, *hi);
}

}  // namespace myoflow::tool
