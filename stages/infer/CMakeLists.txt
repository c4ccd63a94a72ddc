add_executable(myoflow-infer main.cpp)
target_link_libraries(myoflow-infer PRIVATE myoflow::model myoflow::features myoflow::runtime ZLIB::ZLIB Threads::Threads)
myoflow_warnings(myoflow-infer)
