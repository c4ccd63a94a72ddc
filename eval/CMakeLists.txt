# myoflow::eval — the evaluation harness under `myoflow eval` and `myoflow bench latency`: the
# calibration methods by name beside the references (methods.hpp), the paper's statistics, the
# comparison tables, the job runner, and a graph's algorithmic delay. The protocols that load
# datasets and launch graphs are the tool's commands (tools/myoflow).
file(GLOB MYOFLOW_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_eval ${MYOFLOW_EVAL_SOURCES})
add_library(myoflow::eval ALIAS myoflow_eval)
myoflow_export(myoflow_eval eval)
target_link_libraries(myoflow_eval PUBLIC myoflow::adapt myoflow::pipeline myoflow::filter myoflow::runtime
                      PRIVATE myoflow::plot Threads::Threads)
myoflow_warnings(myoflow_eval)
