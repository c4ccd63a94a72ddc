# myoflow::eval — the evaluation harness under `myoflow eval` and `myoflow bench latency`: a
# source's windows in memory (extract.hpp) and as training data (data.hpp), the calibration
# methods by name beside the references (methods.hpp), the offline protocols (protocols.hpp), the
# paper's statistics, the comparison tables, the job runner, and a graph's algorithmic delay. The
# live protocol, which launches the demo's process graph, is the tool's (tools/myoflow).
file(GLOB MYOFLOW_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_eval ${MYOFLOW_EVAL_SOURCES})
add_library(myoflow::eval ALIAS myoflow_eval)
myoflow_export(myoflow_eval eval)
target_link_libraries(myoflow_eval PUBLIC myoflow::adapt myoflow::model myoflow::features myoflow::ingest myoflow::pipeline
                      myoflow::filter myoflow::runtime
                      PRIVATE myoflow::plot Threads::Threads)
myoflow_warnings(myoflow_eval)
