// The web monitor over HTTP, without a browser (tests/browser has the browser test): what
// `myoflow launch --web` serves and refuses, and `myoflow monitor` attached beside a launch.

#include <doctest/doctest.h>
#include <httplib.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <regex>
#include <thread>

#include <fmt/format.h>

#include "myoflow/runtime/process.hpp"
#include "harness.hpp"

using namespace myoflow::runtime;

namespace {

const std::string graphs = std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/";

// The port the log names after `prefix` (e.g. "web monitor: http://127.0.0.1:"), once it does.
int port_in(const std::string& log, const std::string& prefix) {
  for (int i = 0; i < 300; ++i) {
    std::smatch m;
    const std::string text = myoflow::test::text_of(log);
    if (std::regex_search(text, m, std::regex(std::regex_replace(prefix, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
                                              "([0-9]+)/")))
      return std::stoi(m[1]);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return -1;
}

// /api/state once it shows `node` running with a rate above 0, or the last state seen.
std::string running_state(httplib::Client& c, const std::string& node) {
  std::string last;
  const std::regex running("\\{\"id\":\"" + node + "\",\"stage\":\"[a-z]+\",\"state\":\"running\"[^}]*\"rate_hz\":([0-9.]+)");
  for (int i = 0; i < 150; ++i) {
    if (auto r = c.Get("/api/state"); r && r->status == 200) {
      last = r->body;
      std::smatch m;
      if (std::regex_search(last, m, running) && std::stod(m[1]) > 0) return last;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return last;
}

}  // namespace

TEST_SUITE("integration.web") {

TEST_CASE("with --web the launcher serves the graph live on loopback, refuses what it must, and myoflow monitor attaches") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-web").string();
  std::filesystem::create_directories(dir);
  ChildProcess::Options lo;
  lo.stdout_path = dir + "/launch.out";
  lo.stderr_path = dir + "/launch.log";
  auto launch = ChildProcess::spawn({executable_dir() + "/myoflow", "launch", graphs + "signal.yaml", "ingest.pace=realtime",
                                     "--web", "127.0.0.1:0", "--web-token", "s3cret", "--work-dir", dir + "/work"},
                                    lo);
  const int port = port_in(lo.stderr_path, "web monitor: http://127.0.0.1:");
  REQUIRE_MESSAGE(port > 0, myoflow::test::text_of(lo.stderr_path));
  CHECK(myoflow::test::text_of(lo.stderr_path).find("#token=s3cret") != std::string::npos);
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(10);

  // The graph as its file defines it, then live numbers.
  auto g = c.Get("/api/graph");
  REQUIRE(g);
  CHECK(g->status == 200);
  for (const char* node : {"ingest", "filter", "features", "sink"})
    CHECK(g->body.find(std::string("{\"id\":\"") + node + "\"") != std::string::npos);
  CHECK(g->body.find("\"topic\":\"raw\",\"type\":\"SampleBlock\",\"transport\":\"iox\",\"from\":\"ingest\"") !=
        std::string::npos);
  const std::string state = running_state(c, "ingest");
  INFO(state);
  CHECK(state.find("\"shared_memory\":true,\"loaned\":true") != std::string::npos);
  CHECK(state.find("\"last_log\":\"") != std::string::npos);
  auto page = c.Get("/");
  REQUIRE(page);
  CHECK(page->status == 200);
  CHECK(page->get_header_value("Content-Type").rfind("text/html", 0) == 0);
  CHECK(page->body.find("/uplot.js") != std::string::npos);
  for (const char* asset : {"/uplot.js", "/uplot.css", "/monitor.js", "/monitor.css"}) {
    auto a = c.Get(asset);
    REQUIRE(a);
    CHECK_MESSAGE(a->status == 200, asset);
  }

  // The stream: the graph first, then a status within a second or so.
  std::string sse;
  c.Get("/api/stream", [&](const char* data, std::size_t n) {
    sse.append(data, n);
    return sse.find("event: status") == std::string::npos;
  });
  CHECK(sse.rfind("retry: 2000\nevent: graph\ndata: {\"graph\":\"signal\"", 0) == 0);
  CHECK(sse.find("event: status\ndata: {\"t\":") != std::string::npos);

  // Refusals, each with its reason.
  auto none = c.Post("/api/adapt-now", "", "text/plain");
  REQUIRE(none);
  CHECK(none->status == 401);
  CHECK(none->body.find("token") != std::string::npos);
  auto wrong = c.Post("/api/adapt-now", httplib::Headers{{"Authorization", "Bearer s3crex"}}, "", "text/plain");
  REQUIRE(wrong);
  CHECK(wrong->status == 403);
  auto right = c.Post("/api/adapt-now", httplib::Headers{{"Authorization", "Bearer s3cret"}}, "", "text/plain");
  REQUIRE(right);
  CHECK(right->status == 409);  // the right token, but this graph has no adapt node
  CHECK(right->body.find("no adapt node") != std::string::npos);
  auto lost = c.Get("/nowhere");
  REQUIRE(lost);
  CHECK(lost->status == 404);
  auto method = c.Delete("/api/graph");
  REQUIRE(method);
  CHECK(method->status == 405);
  CHECK(method->get_header_value("Allow") == "GET");
  auto big = c.Post("/api/adapt-now", std::string(10000, 'x'), "text/plain");
  REQUIRE(big);
  CHECK(big->status == 413);
  auto rebound = c.Get("/api/graph", httplib::Headers{{"Host", "attacker.example:80"}});
  REQUIRE(rebound);
  CHECK(rebound->status == 403);  // a DNS-rebinding page's Host
  CHECK(rebound->body.find("graph") == std::string::npos);

  // myoflow monitor beside the launch: the same nodes, from their StageStats.
  ChildProcess::Options mo;
  mo.stdout_path = dir + "/monitor.out";
  mo.stderr_path = dir + "/monitor.log";
  auto monitor = ChildProcess::spawn({executable_dir() + "/myoflow", "monitor", graphs + "signal.yaml", "ingest.pace=realtime",
                                      "--web", "127.0.0.1:0", "--logs", dir + "/work"},
                                     mo);
  const int attached = port_in(mo.stderr_path, "web monitor of graph signal: http://127.0.0.1:");
  REQUIRE_MESSAGE(attached > 0, myoflow::test::text_of(mo.stderr_path));
  httplib::Client m(fmt::format("http://127.0.0.1:{}", attached));
  const std::string seen = running_state(m, "features");
  CHECK_MESSAGE(seen.find("\"id\":\"features\",\"stage\":\"features\",\"state\":\"running\"") != std::string::npos, seen);
  monitor.signal(SIGTERM);
  const auto mcode = monitor.wait(30);
  REQUIRE(mcode.has_value());
  CHECK_MESSAGE(*mcode == 0, myoflow::test::text_of(mo.stderr_path));

  // A page connected when the graph ends gets the final status, then "end".
  std::string last;
  std::thread reader([&] {
    httplib::Client r("127.0.0.1", port);
    r.set_read_timeout(30);
    r.Get("/api/stream", [&](const char* data, std::size_t n) {
      last.append(data, n);
      return true;
    });
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  launch.signal(SIGTERM);
  reader.join();
  CHECK(last.find("event: end\ndata: {}") != std::string::npos);
  CHECK(last.find("\"state\":\"exited\"") != std::string::npos);  // the final status, every node ended
  const auto code = launch.wait(60);
  REQUIRE(code.has_value());
  CHECK_MESSAGE(*code == 0, myoflow::test::text_of(lo.stderr_path));
  CHECK(!c.Get("/api/graph"));  // it stopped serving with the graph
}

}
