#pragma once
// The web monitor's files (pipeline/web and uPlot), built into the library by cmake/embed.cmake.

#include <span>
#include <string_view>

namespace myoflow::pipeline {

struct WebAsset {
  std::string_view path;  // URL path: "/", "/monitor.js", ...
  std::string_view type;  // Content-Type
  std::string_view body;
};

std::span<const WebAsset> web_assets();

}  // namespace myoflow::pipeline
