cmake_minimum_required(VERSION 3.25)
# C as well as C++: the idlc-generated type descriptors are C and must be compiled as C.
project(myoflow VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Release (default) or Debug" FORCE)
endif()

set(MYOFLOW_TOP_LEVEL ${PROJECT_IS_TOP_LEVEL})
option(MYOFLOW_BUILD_TESTS "Build the unit and integration tests" ${MYOFLOW_TOP_LEVEL})
option(MYOFLOW_BUILD_BENCH "Build the benchmarks" ${MYOFLOW_TOP_LEVEL})
# libFuzzer targets of the parsers of outside data (tests/fuzz, run by tests/fuzz/run.sh). Clang only,
# in a build directory of its own: everything it compiles is instrumented for the fuzzer, ASan and UBSan.
option(MYOFLOW_FUZZ "Build the libFuzzer targets (clang; its own build directory, e.g. build-fuzz)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every executable lands in one folder, so the `myoflow` tool finds the stages beside itself.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

find_package(iceoryx_binding_c REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)  # double precision: features match the fixtures to 1e-9
find_program(IOX_ROUDI iox-roudi REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # CRC-32 and the bundled recording
find_package(yaml-cpp REQUIRED)  # graph files

# Warnings in our own code only; the generated C gets the same set minus the pedantic checks its
# macros trip. As errors with MYOFLOW_WERROR, which CI turns on (.ci/run); off by default, so that
# a user or a project that adds myoflow with add_subdirectory, perhaps with a newer compiler that
# warns more, gets the warnings without failing on them.
option(MYOFLOW_WERROR "Treat compiler warnings in myoflow's code as errors (CI turns it on)" OFF)
set(MYOFLOW_CXX_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Wnull-dereference -Wdouble-promotion)
set(MYOFLOW_C_WARNINGS -Wall -Wextra)
if(MYOFLOW_WERROR)
  list(APPEND MYOFLOW_CXX_WARNINGS -Werror)
  list(APPEND MYOFLOW_C_WARNINGS -Werror)
endif()
function(myoflow_warnings target)
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${MYOFLOW_CXX_WARNINGS}>
                                           $<$<COMPILE_LANGUAGE:C>:${MYOFLOW_C_WARNINGS}>)
endfunction()

if(MYOFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MYOFLOW_FUZZ needs clang (libFuzzer): configure a build directory of its own with "
                        "CC=clang CXX=clang++, e.g. tests/fuzz/run.sh does")
  endif()
  # Every UBSan finding aborts (a crash the fuzzer keeps), none is only printed.
  # Line tables are enough for the stack traces and compile faster than full -g.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
                      -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

# AddressSanitizer and UndefinedBehaviorSanitizer over everything we compile, in a build directory of
# its own (.ci/run: build-asan). Any UB finding aborts, so a test that trips one fails.
option(MYOFLOW_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(MYOFLOW_SANITIZE)
  if(MYOFLOW_FUZZ)
    message(FATAL_ERROR "MYOFLOW_FUZZ already instruments with ASan and UBSan; leave MYOFLOW_SANITIZE off")
  endif()
  # GCC 12's -Wmaybe-uninitialized misfires inside libstdc++ (std::regex, std::function) under ASan's
  # instrumentation; the Release build keeps the warning as an error.
  # -O1 rather than the build type's -O3: under both sanitizers GCC takes about half as long at
  # -O1 over the Eigen code (stages/model: 64 s against 143 s for lda.cpp), and CI builds this tree
  # from scratch. It is also what the sanitizers' authors advise for readable reports.
  # -g1: line tables are enough for the reports.
  foreach(lang C CXX)
    string(REGEX REPLACE "-O[0-9s]" "-O1" CMAKE_${lang}_FLAGS_RELEASE "${CMAKE_${lang}_FLAGS_RELEASE}")
  endforeach()
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1
                      $<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every library is exported as myoflow::<name>, for an out-of-tree stage or tool: found with
# find_package(myoflow) after `cmake --install`, or built with add_subdirectory (examples/stage).
include(GNUInstallDirs)
function(myoflow_export target name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS ${target} EXPORT myoflowTargets)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(schemas)
add_subdirectory(runtime)
add_subdirectory(plot)
add_subdirectory(stages)
add_subdirectory(pipeline)
add_subdirectory(eval)
add_subdirectory(tools/myoflow)
if(MYOFLOW_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MYOFLOW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MYOFLOW_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# ---- install: the tools and stages, the deploy configs, the libraries and the plug-in ABI ----
include(CMakePackageConfigHelpers)
add_library(myoflow_plugin INTERFACE)
add_library(myoflow::plugin ALIAS myoflow_plugin)
set_target_properties(myoflow_plugin PROPERTIES EXPORT_NAME plugin)
target_include_directories(myoflow_plugin INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/stages/features/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS myoflow_plugin EXPORT myoflowTargets)
install(FILES stages/features/include/myoflow/features/plugin.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/myoflow/features)
install(EXPORT myoflowTargets NAMESPACE myoflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/myoflow)
export(EXPORT myoflowTargets NAMESPACE myoflow:: FILE ${PROJECT_BINARY_DIR}/myoflowTargets.cmake)
configure_package_config_file(cmake/myoflowConfig.cmake.in ${PROJECT_BINARY_DIR}/myoflowConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/myoflow)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/myoflowConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/myoflowConfig.cmake ${PROJECT_BINARY_DIR}/myoflowConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/myoflow)
# The programs: the tool, the stages, the bundle writer and the benchmarks (not the test programs).
# OPTIONAL: a tree built for some targets only (CI's sanitizer tree) installs what it built.
install(TARGETS myoflow myoflow-adapt myoflow-features myoflow-filter myoflow-infer myoflow-ingest myoflow-bundle
                myoflow-record myoflow-relabel myoflow-relay myoflow-sink OPTIONAL)
if(MYOFLOW_BUILD_BENCH)
  install(TARGETS myoflow-bench-compute myoflow-bench-inference myoflow-bench-pingpong myoflow-bench-raw-iox
                  myoflow-bench-raw-dds myoflow-bench-adapt OPTIONAL)
endif()
install(FILES deploy/cyclonedds-shm.xml deploy/cyclonedds-udp.xml deploy/roudi.toml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/myoflow)
