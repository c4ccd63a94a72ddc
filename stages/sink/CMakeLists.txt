add_library(myoflow_sink src/stage_params.cpp src/latency_report.cpp src/accuracy_report.cpp src/trace_records.cpp src/trace_recorder.cpp
            src/latency_stats.cpp src/dumps.cpp)
add_library(myoflow::sink ALIAS myoflow_sink)
myoflow_export(myoflow_sink sink)
target_link_libraries(myoflow_sink PUBLIC myoflow::schemas myoflow::runtime)
myoflow_warnings(myoflow_sink)

add_executable(myoflow-sink main.cpp)
target_link_libraries(myoflow-sink PRIVATE myoflow::sink myoflow::runtime)
myoflow_warnings(myoflow-sink)
