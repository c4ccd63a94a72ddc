# myoflow::features — windowing and feature sets (built-ins and plug-ins); myoflow-features.
file(GLOB MYOFLOW_FEATURES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_features ${MYOFLOW_FEATURES_SOURCES})
add_library(myoflow::features ALIAS myoflow_features)
myoflow_export(myoflow_features features)
target_link_libraries(myoflow_features PUBLIC myoflow::runtime myoflow::filter PRIVATE PkgConfig::FFTW3 ${CMAKE_DL_LIBS})
myoflow_warnings(myoflow_features)
# Vector log for TSD's log-power loop only (see the file's comment); nothing else gets fast-math.
set_source_files_properties(src/tsd_log_power.cpp PROPERTIES COMPILE_OPTIONS "-ffast-math;-fopenmp-simd")
# OpenMP SIMD pragmas (reductions) in the feature kernels; no OpenMP runtime, no threads.
set_source_files_properties(src/tsd.cpp PROPERTIES COMPILE_OPTIONS "-fopenmp-simd")

add_executable(myoflow-features main.cpp)
target_link_libraries(myoflow-features PRIVATE myoflow::features myoflow::runtime)
myoflow_warnings(myoflow-features)
