add_executable(myoflow main.cpp demo.cpp bench_transport.cpp extract.cpp features_cmd.cpp model_cmd.cpp)
target_link_libraries(myoflow PRIVATE myoflow::runtime myoflow::ingest myoflow::filter myoflow::features myoflow::model myoflow::pipeline CLI11::CLI11 ZLIB::ZLIB)
target_compile_definitions(myoflow PRIVATE MYOFLOW_VERSION="${PROJECT_VERSION}")
myoflow_warnings(myoflow)
