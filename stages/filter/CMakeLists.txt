# myoflow::filter — Butterworth band-pass and notch design, streaming SOS and reference-mode filtering; myoflow-filter.
file(GLOB MYOFLOW_FILTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_filter ${MYOFLOW_FILTER_SOURCES})
add_library(myoflow::filter ALIAS myoflow_filter)
myoflow_export(myoflow_filter filter)
target_link_libraries(myoflow_filter PUBLIC myoflow::runtime)
myoflow_warnings(myoflow_filter)

add_executable(myoflow-filter main.cpp)
target_link_libraries(myoflow-filter PRIVATE myoflow::filter myoflow::runtime)
myoflow_warnings(myoflow-filter)
