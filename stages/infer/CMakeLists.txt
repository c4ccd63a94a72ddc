# myoflow::infer — the model swaps (ModelWorker) and the decision post-processing (reject_below,
# vote) of the infer stage; myoflow-infer.
file(GLOB MYOFLOW_INFER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_infer ${MYOFLOW_INFER_SOURCES})
add_library(myoflow::infer ALIAS myoflow_infer)
myoflow_export(myoflow_infer infer)
target_link_libraries(myoflow_infer PUBLIC myoflow::model myoflow::runtime Threads::Threads)
myoflow_warnings(myoflow_infer)

add_executable(myoflow-infer main.cpp)
target_link_libraries(myoflow-infer PRIVATE myoflow::infer myoflow::model myoflow::runtime)
myoflow_warnings(myoflow-infer)
