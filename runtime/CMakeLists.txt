# myoflow::runtime — transport (iceoryx, Cyclone DDS), node lifecycle, clock, trace, logging, config.

# The DDS configurations of deploy/ are compiled in, so a process can never run without one.
file(READ ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-shm.xml MYOFLOW_DDS_SHM_XML)
file(READ ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-udp.xml MYOFLOW_DDS_UDP_XML)
configure_file(src/dds_config_xml.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/dds_config_xml.hpp @ONLY)

add_library(myoflow_runtime
  src/dds_config.cpp
  src/dds_port.cpp
  src/iox_port.cpp
  src/latency_histogram.cpp
  src/log.cpp
  src/node.cpp
  src/npy.cpp
  src/params.cpp
  src/process.cpp
  src/roudi.cpp
  src/roudi_watch.cpp
  src/roudi_config.cpp
  src/scheduling.cpp
  src/seq_tracker.cpp
  src/csv.cpp
  src/text.cpp
  src/trace.cpp
  src/transport.cpp)
add_library(myoflow::runtime ALIAS myoflow_runtime)
target_include_directories(myoflow_runtime PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
myoflow_export(myoflow_runtime runtime)
target_link_libraries(myoflow_runtime
  PUBLIC myoflow::schemas fmt::fmt ZLIB::ZLIB
  PRIVATE iceoryx_binding_c::iceoryx_binding_c CycloneDDS::ddsc Threads::Threads)
myoflow_warnings(myoflow_runtime)
