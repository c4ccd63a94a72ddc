# myoflow::relabel — pseudo-labels from a classifier's softmax sequence: the SCADANN stability
# heuristic and the multiple-vote baseline. Used by `myoflow adapt`, `myoflow relabel` and the
# online relabel stage.
file(GLOB MYOFLOW_RELABEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_relabel ${MYOFLOW_RELABEL_SOURCES})
add_library(myoflow::relabel ALIAS myoflow_relabel)
myoflow_export(myoflow_relabel relabel)
target_link_libraries(myoflow_relabel PUBLIC myoflow::runtime)
myoflow_warnings(myoflow_relabel)

# The online relabel stage (build/bin/myoflow-relabel).
add_executable(myoflow-relabel main.cpp)
target_link_libraries(myoflow-relabel PRIVATE myoflow::relabel myoflow::runtime Threads::Threads)
myoflow_warnings(myoflow-relabel)
