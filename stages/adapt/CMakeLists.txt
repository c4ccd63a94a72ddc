# myoflow::adapt — training and unsupervised adaptation of the networks: supervised,
# recalibration, AdaBN, DANN, VADA, DIRT-T, MV and SCADANN (docs/adaptation.md).
file(GLOB MYOFLOW_ADAPT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_adapt ${MYOFLOW_ADAPT_SOURCES})
add_library(myoflow::adapt ALIAS myoflow_adapt)
myoflow_export(myoflow_adapt adapt)
target_link_libraries(myoflow_adapt PUBLIC myoflow::model myoflow::relabel myoflow::runtime)
myoflow_warnings(myoflow_adapt)

# The adapt stage (build/bin/myoflow-adapt): its main is outside src/, so not in the library.
add_executable(myoflow-adapt main.cpp)
target_link_libraries(myoflow-adapt PRIVATE myoflow::adapt myoflow::runtime Threads::Threads)
myoflow_warnings(myoflow-adapt)
