add_library(myoflow_ingest src/synthetic.cpp)
add_library(myoflow::ingest ALIAS myoflow_ingest)
target_include_directories(myoflow_ingest PUBLIC include)
target_link_libraries(myoflow_ingest PUBLIC myoflow::schemas myoflow::runtime)
myoflow_warnings(myoflow_ingest)

add_executable(myoflow-ingest main.cpp)
target_link_libraries(myoflow-ingest PRIVATE myoflow::ingest myoflow::runtime)
myoflow_warnings(myoflow-ingest)
