find_package(doctest REQUIRED)
include(doctest)

# doctest's runner (main.cpp), compiled once for the four test programs.
add_library(myoflow_test_main OBJECT main.cpp)
target_link_libraries(myoflow_test_main PUBLIC doctest::doctest)

# Unit tests: pure computation, no IPC; run anywhere.
# tests/unit/<module>/<thing>_test.cpp mirrors the header it tests.
file(GLOB MYOFLOW_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*/*_test.cpp)
add_executable(myoflow_unit_tests $<TARGET_OBJECTS:myoflow_test_main> ${MYOFLOW_UNIT_TESTS})
target_link_libraries(myoflow_unit_tests PRIVATE doctest::doctest myoflow::runtime myoflow::ingest myoflow::filter
                      myoflow::features myoflow::sink myoflow::plot myoflow::model myoflow::relabel myoflow::adapt myoflow::pipeline myoflow::record myoflow::infer myoflow::eval)
if(MYOFLOW_SANITIZE)
  # The sanitizer tree is built at -O1, where GCC 12 takes the replaced operator delete's free()
  # for a mismatch with the replaced operator new (which calls malloc): a false positive.
  set_source_files_properties(unit/model/allocation_counter_test.cpp PROPERTIES COMPILE_OPTIONS -Wno-mismatched-new-delete)
endif()
# The pipeline tests ask the stage executables to describe themselves.
add_dependencies(myoflow_unit_tests myoflow myoflow-ingest myoflow-filter myoflow-features myoflow-infer myoflow-relay myoflow-sink myoflow-relabel myoflow-adapt myoflow-record)
# Where the fixtures are: MYOFLOW_FIXTURES (environment) overrides the shared/ folder beside the repository.
target_compile_definitions(myoflow_unit_tests PRIVATE MYOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
myoflow_warnings(myoflow_unit_tests)
doctest_discover_tests(myoflow_unit_tests TEST_PREFIX "unit: ")

# Oracle tests: the LibEMG features against their definitions written out independently in
# Python (tests/oracle/libemg_features.py: NumPy, SciPy, PyWavelets from Debian), which CTest runs
# first, on the same fixture windows as the unit tests; its output is MYOFLOW_ORACLE_DIR.
find_program(MYOFLOW_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)  # Debian's, where install-deps puts SciPy
if(NOT MYOFLOW_PYTHON3)
  find_program(MYOFLOW_PYTHON3 python3 REQUIRED)
endif()
set(MYOFLOW_ORACLE_OUT ${CMAKE_CURRENT_BINARY_DIR}/oracle/libemg)
add_executable(myoflow_oracle_tests $<TARGET_OBJECTS:myoflow_test_main> oracle/libemg_features_test.cpp)
target_link_libraries(myoflow_oracle_tests PRIVATE doctest::doctest myoflow::features myoflow::runtime)
myoflow_warnings(myoflow_oracle_tests)
add_test(NAME "oracle: libemg_features.py recomputes the LibEMG features"
         COMMAND ${MYOFLOW_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/oracle/libemg_features.py ${MYOFLOW_ORACLE_OUT})
set_tests_properties("oracle: libemg_features.py recomputes the LibEMG features" PROPERTIES FIXTURES_SETUP libemg_oracle)
doctest_discover_tests(myoflow_oracle_tests TEST_PREFIX "oracle: "
                       PROPERTIES FIXTURES_REQUIRED libemg_oracle ENVIRONMENT MYOFLOW_ORACLE_DIR=${MYOFLOW_ORACLE_OUT})

# Integration tests: real RouDi, real Cyclone DDS, separate processes. Every test case runs in
# private namespaces (isolate.sh), so cases run in parallel and leave nothing behind.
add_executable(myoflow-test-peer integration/peer.cpp)
target_link_libraries(myoflow-test-peer PRIVATE myoflow::runtime iceoryx_binding_c::iceoryx_binding_c)
myoflow_warnings(myoflow-test-peer)

add_executable(myoflow_integration_tests $<TARGET_OBJECTS:myoflow_test_main> integration/demo_test.cpp integration/infer_test.cpp integration/launch_test.cpp integration/multihost_test.cpp integration/signal_test.cpp
               integration/transport_test.cpp integration/selfcal_test.cpp integration/bench_latency_test.cpp integration/security_test.cpp
               integration/web_monitor_test.cpp
               integration/record_test.cpp)
target_link_libraries(myoflow_integration_tests PRIVATE doctest::doctest myoflow::runtime myoflow::features myoflow::sink
                      myoflow::ingest myoflow::record PkgConfig::HTTPLIB)
# The example plug-in, built out of tree against an installed copy by the plugin_built fixture.
set(MYOFLOW_PLUGIN_SCRATCH ${CMAKE_CURRENT_BINARY_DIR}/plugin-example)
target_compile_definitions(myoflow_integration_tests PRIVATE MYOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           MYOFLOW_PLUGIN_SCRATCH="${MYOFLOW_PLUGIN_SCRATCH}")
myoflow_warnings(myoflow_integration_tests)
add_dependencies(myoflow_integration_tests myoflow-test-peer myoflow myoflow-ingest myoflow-relay myoflow-sink
                 myoflow-filter myoflow-features myoflow-infer myoflow-relabel myoflow-adapt myoflow-record)
set_target_properties(myoflow_integration_tests PROPERTIES
  CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_SOURCE_DIR}/isolate.sh)
doctest_discover_tests(myoflow_integration_tests TEST_PREFIX "integration: "
  PROPERTIES TIMEOUT 300 ENVIRONMENT "MYOFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR}" FIXTURES_REQUIRED plugin_built)

# Fault tests: kill a stage, RouDi, adapt or the launcher mid-run; a slow subscriber; a soak of
# the whole graph (MYOFLOW_SOAK_S seconds, default 60). Isolated like the integration tests.
add_executable(myoflow-fault-probe fault/probe.cpp)
find_package(iceoryx_posh REQUIRED)  # die-locked reaches a port's mutex through the C++ runtime
target_link_libraries(myoflow-fault-probe PRIVATE myoflow::runtime iceoryx_posh::iceoryx_posh)
myoflow_warnings(myoflow-fault-probe)
file(GLOB MYOFLOW_FAULT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fault/*_test.cpp)
add_executable(myoflow_fault_tests $<TARGET_OBJECTS:myoflow_test_main> ${MYOFLOW_FAULT_TESTS})
target_link_libraries(myoflow_fault_tests PRIVATE doctest::doctest myoflow::runtime)
target_compile_definitions(myoflow_fault_tests PRIVATE MYOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
myoflow_warnings(myoflow_fault_tests)
add_dependencies(myoflow_fault_tests myoflow-fault-probe myoflow myoflow-ingest myoflow-filter myoflow-features
                 myoflow-infer myoflow-sink myoflow-relabel myoflow-adapt)
set_target_properties(myoflow_fault_tests PROPERTIES CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_SOURCE_DIR}/isolate.sh)
doctest_discover_tests(myoflow_fault_tests TEST_PREFIX "fault: "
  PROPERTIES TIMEOUT 180 ENVIRONMENT "MYOFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

add_test(NAME "plugin: the example plug-in and the example stage build against the installed package"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plugin/build_example.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${MYOFLOW_PLUGIN_SCRATCH})
set_tests_properties("plugin: the example plug-in and the example stage build against the installed package" PROPERTIES
  FIXTURES_SETUP plugin_built TIMEOUT 300)
add_test(NAME "plugin: the example stage builds with myoflow added by add_subdirectory"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plugin/build_with_sources.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/stage-with-sources)
set_tests_properties("plugin: the example stage builds with myoflow added by add_subdirectory" PROPERTIES TIMEOUT 600)

# doctest names become ctest names and filters: a ';' or '[' in one silently runs no test.
add_test(NAME "lint: no test name holds a character that breaks ctest"
         COMMAND sh -c "! grep -rnE 'TEST_CASE\\(\"[^\"]*[][;]' ${CMAKE_CURRENT_SOURCE_DIR}/unit ${CMAKE_CURRENT_SOURCE_DIR}/integration ${CMAKE_CURRENT_SOURCE_DIR}/fault ${CMAKE_CURRENT_SOURCE_DIR}/bench ${CMAKE_CURRENT_SOURCE_DIR}/oracle")

# The conformance harness a plug-in author uses, run on a built-in against the reference fixtures.
add_test(NAME "tool: myoflow features check passes htd against the LibEMG fixture and fails a wrong set"
         COMMAND sh -c "$<TARGET_FILE:myoflow> features check --set htd --windows ${CMAKE_CURRENT_SOURCE_DIR}/data/fixtures/filter/windows_filtered.npy --expected ${CMAKE_CURRENT_SOURCE_DIR}/data/fixtures/features/libemg_HTD.npy --rtol 1e-9 && ! $<TARGET_FILE:myoflow> features check --set hjorth --option nothing=1 --windows ${CMAKE_CURRENT_SOURCE_DIR}/data/fixtures/filter/windows_filtered.npy --expected ${CMAKE_CURRENT_SOURCE_DIR}/data/fixtures/features/libemg_HTD.npy 2>/dev/null")

# Benchmark commands in their short modes (seconds), as CI runs them; built with the benchmarks.
if(TARGET myoflow-bench-compute)
  add_executable(myoflow_bench_tests $<TARGET_OBJECTS:myoflow_test_main> bench/bench_test.cpp)
  target_link_libraries(myoflow_bench_tests PRIVATE doctest::doctest myoflow::runtime)
  myoflow_warnings(myoflow_bench_tests)
  add_dependencies(myoflow_bench_tests myoflow myoflow-bench-pingpong myoflow-bench-compute myoflow-bench-inference
                   myoflow-bench-adapt)
  set_target_properties(myoflow_bench_tests PROPERTIES CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_SOURCE_DIR}/isolate.sh)
  doctest_discover_tests(myoflow_bench_tests TEST_PREFIX "bench: "
    PROPERTIES TIMEOUT 300 ENVIRONMENT "MYOFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  add_test(NAME "bench: myoflow-bench-gemm times the networks' product at one and two threads"
           COMMAND $<TARGET_FILE:myoflow-bench-gemm> --benchmark_min_time=0.001 --benchmark_filter=tsd)
endif()

# The graph fuzz target reads the stages' descriptions from tests/fuzz/stages/ (it cannot start the
# stages); they must stay what the stages say of themselves.
add_test(NAME "lint: tests/fuzz/stages holds what every stage's --describe prints"
         COMMAND sh -c "for s in ingest filter features infer relabel adapt relay sink; do $<TARGET_FILE_DIR:myoflow>/myoflow-$s --describe | cmp -s - ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/stages/$s.txt || { echo \"tests/fuzz/stages/$s.txt is stale: regenerate it with myoflow-$s --describe\"; exit 1; }; done")

# The web monitor in a real browser (tests/browser/monitor_test.mjs): Debian's chromium driven by
# puppeteer-core (npm, installed into tests/browser by deploy/install-deps.sh), in private
# namespaces like the integration tests. Leaves monitor.png, the page's screenshot, in
# <build>/tests/browser.
find_program(MYOFLOW_NODE node)
find_program(MYOFLOW_CHROMIUM chromium)
if(NOT MYOFLOW_NODE OR NOT MYOFLOW_CHROMIUM OR NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/browser/node_modules/puppeteer-core)
  message(FATAL_ERROR "the browser test needs node, chromium and tests/browser/node_modules/puppeteer-core: run "
                      "deploy/install-deps.sh, then cmake again (or -DMYOFLOW_BUILD_TESTS=OFF)")
endif()
add_test(NAME "browser: myoflow demo --web shows the graph, live numbers, predictions and the loop, and guards its action"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/isolate.sh ${MYOFLOW_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/monitor_test.mjs
                 $<TARGET_FILE:myoflow> ${MYOFLOW_CHROMIUM} ${CMAKE_CURRENT_BINARY_DIR}/browser)
set_tests_properties("browser: myoflow demo --web shows the graph, live numbers, predictions and the loop, and guards its action"
                     PROPERTIES TIMEOUT 420)
