# myoflow::pipeline — graph files, their validation (graph check / dot), the launcher and its
# live views (terminal, web).

# The web monitor's page: pipeline/web's own files and uPlot (npm, installed by
# deploy/install-deps.sh into pipeline/web/node_modules), built into the library as bytes.
set(web ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(uplot ${web}/node_modules/uplot/dist)
if(NOT EXISTS ${uplot}/uPlot.iife.min.js)
  message(FATAL_ERROR "${uplot}/uPlot.iife.min.js is missing: the web monitor's page is built with uPlot. "
                      "Run deploy/install-deps.sh (it runs npm ci in pipeline/web), then cmake again.")
endif()
set(web_files
    "/|${web}/index.html"
    "/monitor.js|${web}/monitor.js"
    "/monitor.css|${web}/monitor.css"
    "/uplot.js|${uplot}/uPlot.iife.min.js"
    "/uplot.css|${uplot}/uPlot.min.css")
set(web_inputs ${web}/index.html ${web}/monitor.js ${web}/monitor.css ${uplot}/uPlot.iife.min.js ${uplot}/uPlot.min.css)
list(JOIN web_files "^" web_files_arg)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
                   COMMAND ${CMAKE_COMMAND} "-DFILES=${web_files_arg}" -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
                           -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
                   DEPENDS ${web_inputs} ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
                   COMMENT "Building the web monitor's page into web_assets.cpp" VERBATIM)

# cpp-httplib (Debian's libcpp-httplib-dev, a compiled library): its pkg-config flags must match
# the ones the library was built with, TLS and compression included, though we serve plain HTTP.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)  # GLOBAL: the integration tests are its clients

add_library(myoflow_pipeline src/graph.cpp src/check.cpp src/preflight.cpp src/status.cpp src/launcher.cpp src/cpu_latency_hold.cpp
                             src/web_monitor.cpp src/attach.cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_library(myoflow::pipeline ALIAS myoflow_pipeline)
target_include_directories(myoflow_pipeline PRIVATE src)
myoflow_export(myoflow_pipeline pipeline)
target_link_libraries(myoflow_pipeline PUBLIC myoflow::runtime PRIVATE yaml-cpp PkgConfig::HTTPLIB Threads::Threads)
myoflow_warnings(myoflow_pipeline)
