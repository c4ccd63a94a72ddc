# myoflow::model — the networks (Spectrogram ConvNet, TSD DNN) on Eigen, LDA and model files.
find_package(ZLIB REQUIRED)  # model files: zlib's CRC-32 (imported targets are per directory, ingest's is not visible here)
file(GLOB MYOFLOW_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_model ${MYOFLOW_MODEL_SOURCES})
add_library(myoflow::model ALIAS myoflow_model)
myoflow_export(myoflow_model model)
target_link_libraries(myoflow_model PUBLIC Eigen3::Eigen myoflow::runtime PRIVATE ZLIB::ZLIB Threads::Threads)
myoflow_warnings(myoflow_model)
# The GEMM micro-kernel alone is built for AVX2 + FMA and only called when the CPU has both
# (src/gemm.hpp); it includes no Eigen or standard-library templates, so nothing compiled for
# AVX2 can be merged into the code the rest of the project runs.
set_source_files_properties(src/gemm_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
# Element loops vectorise only when sqrt need not set errno (Adam) and a compare or a multiply
# may be done for lanes whose value is then not selected (LeakyReLU, masks): no value changes,
# and nothing here reads the floating-point exception flags.
target_compile_options(myoflow_model PRIVATE -fno-trapping-math)
set_source_files_properties(src/adam.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
# im2col's copies are tens of floats each, tens of thousands per batch: vector loops, not one
# memcpy call each (GCC would otherwise recognise the portable loop as memcpy; the flag is
# GCC's, and clang, which builds only the fuzz targets, goes without it).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/runs.cpp PROPERTIES COMPILE_OPTIONS "-fno-tree-loop-distribute-patterns")
endif()
set_source_files_properties(src/runs_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f")
# The AVX-512F kernel likewise: one translation unit, intrinsics only, called only when the CPU has it.
set_source_files_properties(src/gemm_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mfma")
