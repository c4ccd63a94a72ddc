# myoflow::pipeline — graph files, their validation (graph check / dot) and the launcher.
add_library(myoflow_pipeline src/graph.cpp src/check.cpp src/preflight.cpp src/status.cpp src/launcher.cpp)
add_library(myoflow::pipeline ALIAS myoflow_pipeline)
target_include_directories(myoflow_pipeline PUBLIC include)
target_link_libraries(myoflow_pipeline PUBLIC myoflow::runtime PRIVATE yaml-cpp)
myoflow_warnings(myoflow_pipeline)
