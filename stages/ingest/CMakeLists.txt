# myoflow::ingest — sources of recordings (datasets, CSV/NPY, the bundled recording, synthetic); myoflow-ingest;
# myoflow-bundle (packs a 3DC participant into a bundle). rec: reads myoflow::record's recordings.
find_package(ZLIB REQUIRED)

file(GLOB MYOFLOW_INGEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(myoflow_ingest ${MYOFLOW_INGEST_SOURCES})
add_library(myoflow::ingest ALIAS myoflow_ingest)
myoflow_export(myoflow_ingest ingest)
target_link_libraries(myoflow_ingest PUBLIC myoflow::schemas myoflow::runtime PRIVATE myoflow::record ZLIB::ZLIB)
# Where bundled: looks by default (MYOFLOW_BUNDLED in the environment overrides it).
target_compile_definitions(myoflow_ingest PRIVATE
  MYOFLOW_BUNDLED_DEFAULT="${PROJECT_SOURCE_DIR}/data/bundled/3dc-participant1.myob")
myoflow_warnings(myoflow_ingest)

add_executable(myoflow-ingest main.cpp)
target_link_libraries(myoflow-ingest PRIVATE myoflow::ingest myoflow::runtime)
myoflow_warnings(myoflow-ingest)

add_executable(myoflow-bundle bundle_main.cpp)
target_link_libraries(myoflow-bundle PRIVATE myoflow::ingest myoflow::runtime)
myoflow_warnings(myoflow-bundle)
