add_executable(myoflow-bench-pingpong transport/pingpong.cpp)
target_link_libraries(myoflow-bench-pingpong PRIVATE myoflow::runtime)
myoflow_warnings(myoflow-bench-pingpong)
