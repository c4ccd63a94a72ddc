add_executable(myoflow-bench-pingpong transport/pingpong.cpp)
target_link_libraries(myoflow-bench-pingpong PRIVATE myoflow::runtime)
myoflow_warnings(myoflow-bench-pingpong)

find_package(benchmark REQUIRED)
add_executable(myoflow-bench-compute compute/compute_bench.cpp)
target_link_libraries(myoflow-bench-compute PRIVATE myoflow::features myoflow::filter benchmark::benchmark)
myoflow_warnings(myoflow-bench-compute)

add_executable(myoflow-bench-inference inference/inference_bench.cpp)
target_link_libraries(myoflow-bench-inference PRIVATE myoflow::model myoflow::runtime)
target_compile_definitions(myoflow-bench-inference PRIVATE MYOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
myoflow_warnings(myoflow-bench-inference)

add_executable(myoflow-bench-adapt adapt/adapt_bench.cpp)
target_link_libraries(myoflow-bench-adapt PRIVATE myoflow::adapt myoflow::runtime)
target_compile_definitions(myoflow-bench-adapt PRIVATE MYOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
myoflow_warnings(myoflow-bench-adapt)
