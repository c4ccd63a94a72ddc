# An out-of-tree myoflow stage. Two ways to build it:
#   against an installed myoflow:  cmake -S . -B build -DCMAKE_PREFIX_PATH=<myoflow's prefix>
#   beside myoflow's sources:      cmake -S . -B build -DMYOFLOW_SOURCE=<myoflow's source folder>
cmake_minimum_required(VERSION 3.25)
project(myoflow_stage_gain LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

if(MYOFLOW_SOURCE)
  # Only what this stage links is built (EXCLUDE_FROM_ALL): myoflow::runtime and myoflow::schemas.
  add_subdirectory(${MYOFLOW_SOURCE} myoflow EXCLUDE_FROM_ALL)
else()
  find_package(myoflow 0.1 REQUIRED)
endif()

add_executable(myoflow-gain main.cpp)
target_link_libraries(myoflow-gain PRIVATE myoflow::runtime)
target_compile_options(myoflow-gain PRIVATE -Wall -Wextra -Werror)
