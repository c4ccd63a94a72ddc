add_executable(myoflow-relay main.cpp)
target_link_libraries(myoflow-relay PRIVATE myoflow::runtime)
myoflow_warnings(myoflow-relay)
