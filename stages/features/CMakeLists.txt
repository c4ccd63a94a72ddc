# myoflow::features — windowing and feature sets (built-ins and plug-ins); myoflow-features.
file(GLOB MYOFLOW_FEATURES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_features ${MYOFLOW_FEATURES_SOURCES})
add_library(myoflow::features ALIAS myoflow_features)
target_include_directories(myoflow_features PUBLIC include)
target_link_libraries(myoflow_features PUBLIC myoflow::runtime PRIVATE PkgConfig::FFTW3 ${CMAKE_DL_LIBS})
myoflow_warnings(myoflow_features)
