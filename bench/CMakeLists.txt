add_executable(myoflow-bench-pingpong transport/pingpong.cpp)
target_link_libraries(myoflow-bench-pingpong PRIVATE myoflow::runtime)
myoflow_warnings(myoflow-bench-pingpong)

# The raw baselines `myoflow bench transport` measures beside its paths: the iceoryx C API alone,
# and Cyclone DDS alone with loans on shared memory. Neither uses myoflow's runtime or schemas.
add_executable(myoflow-bench-raw-iox transport/raw_iox.c)
target_link_libraries(myoflow-bench-raw-iox PRIVATE iceoryx_binding_c::iceoryx_binding_c m)
myoflow_warnings(myoflow-bench-raw-iox)
idlc_generate(TARGET myoflow_bench_raw_idl FILES transport/raw_dds.idl DEFAULT_EXTENSIBILITY final)
add_executable(myoflow-bench-raw-dds transport/raw_dds.c)
target_link_libraries(myoflow-bench-raw-dds PRIVATE myoflow_bench_raw_idl CycloneDDS::ddsc m)
myoflow_warnings(myoflow-bench-raw-dds)

find_package(benchmark REQUIRED)
add_executable(myoflow-bench-compute compute/compute_bench.cpp)
target_link_libraries(myoflow-bench-compute PRIVATE myoflow::features myoflow::filter benchmark::benchmark)
myoflow_warnings(myoflow-bench-compute)
# The GEMM is internal to the model library (stages/model/src/gemm.hpp), so its bench sees that folder.
add_executable(myoflow-bench-gemm compute/gemm_bench.cpp)
target_include_directories(myoflow-bench-gemm PRIVATE ${PROJECT_SOURCE_DIR}/stages/model/src)
target_link_libraries(myoflow-bench-gemm PRIVATE myoflow::model benchmark::benchmark)
myoflow_warnings(myoflow-bench-gemm)

add_executable(myoflow-bench-inference inference/inference_bench.cpp)
target_link_libraries(myoflow-bench-inference PRIVATE myoflow::model myoflow::runtime)
target_compile_definitions(myoflow-bench-inference PRIVATE MYOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
myoflow_warnings(myoflow-bench-inference)

add_executable(myoflow-bench-adapt adapt/adapt_bench.cpp)
target_link_libraries(myoflow-bench-adapt PRIVATE myoflow::adapt myoflow::runtime)
target_compile_definitions(myoflow-bench-adapt PRIVATE MYOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
myoflow_warnings(myoflow-bench-adapt)
