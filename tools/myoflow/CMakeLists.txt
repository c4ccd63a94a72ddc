add_executable(myoflow main.cpp demo.cpp bench_transport.cpp)
target_link_libraries(myoflow PRIVATE myoflow::runtime CLI11::CLI11)
target_compile_definitions(myoflow PRIVATE MYOFLOW_VERSION="${PROJECT_VERSION}")
myoflow_warnings(myoflow)
