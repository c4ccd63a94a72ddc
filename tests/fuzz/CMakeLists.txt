# libFuzzer targets of every parser of outside data (MYOFLOW_FUZZ=ON, clang; tests/fuzz/run.sh
# builds and runs them). One file per target; each links only the library it fuzzes.

function(myoflow_fuzz_target name)
  add_executable(fuzz-${name} ${name}.cpp)
  target_link_libraries(fuzz-${name} PRIVATE ${ARGN})
  target_link_options(fuzz-${name} PRIVATE -fsanitize=fuzzer)
  myoflow_warnings(fuzz-${name})
  set_target_properties(fuzz-${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endfunction()

myoflow_fuzz_target(csv myoflow::ingest)
myoflow_fuzz_target(dataset_3dc myoflow::ingest)
myoflow_fuzz_target(kanoga myoflow::ingest)
myoflow_fuzz_target(npy myoflow::ingest)
myoflow_fuzz_target(bundle myoflow::ingest)
myoflow_fuzz_target(uri myoflow::ingest)
myoflow_fuzz_target(model_file myoflow::model ZLIB::ZLIB)
# The store alone, not all of myoflow::adapt: the fuzz build need not compile the training code.
myoflow_fuzz_target(session_store myoflow::model)
target_sources(fuzz-session_store PRIVATE ${PROJECT_SOURCE_DIR}/stages/adapt/src/store.cpp)
target_include_directories(fuzz-session_store PRIVATE ${PROJECT_SOURCE_DIR}/stages/adapt/include)
myoflow_fuzz_target(graph myoflow::pipeline)
target_compile_definitions(fuzz-graph PRIVATE MYOFLOW_FUZZ_STAGES="${CMAKE_CURRENT_SOURCE_DIR}/stages")
myoflow_fuzz_target(record myoflow::record)
# Writes corpus/record/'s seed with the record writer (not a fuzz target: no libFuzzer main).
add_executable(fuzz-make-record-seed make_record_seed.cpp)
target_link_libraries(fuzz-make-record-seed PRIVATE myoflow::record)
myoflow_warnings(fuzz-make-record-seed)
set_target_properties(fuzz-make-record-seed PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)

add_custom_target(fuzz DEPENDS fuzz-csv fuzz-dataset_3dc fuzz-kanoga fuzz-npy fuzz-bundle fuzz-uri fuzz-model_file
                  fuzz-session_store fuzz-graph fuzz-record)
