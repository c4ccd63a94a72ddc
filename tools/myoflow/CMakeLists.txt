# The `myoflow` tool: one subcommand per file (commands.hpp), wired up in main.cpp.
file(GLOB MYOFLOW_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(myoflow ${MYOFLOW_TOOL_SOURCES})
target_link_libraries(myoflow PRIVATE myoflow::runtime myoflow::ingest myoflow::filter myoflow::features myoflow::model
                      myoflow::relabel myoflow::adapt myoflow::pipeline myoflow::sink myoflow::plot myoflow::record myoflow::eval CLI11::CLI11 ZLIB::ZLIB)
# MYOFLOW_PAPER_DIR: the paper's table values that `myoflow eval` prints beside its own.
target_compile_definitions(myoflow PRIVATE MYOFLOW_VERSION="${PROJECT_VERSION}"
                           MYOFLOW_PAPER_DIR="${CMAKE_CURRENT_SOURCE_DIR}/paper"
                           MYOFLOW_BUNDLED_KANOGA="${PROJECT_SOURCE_DIR}/data/bundled/kanoga"
                           MYOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
myoflow_warnings(myoflow)
