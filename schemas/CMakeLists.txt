# Topic types: IDL -> C structs and Cyclone DDS type descriptors (idlc from cyclonedds-tools).
set(MYOFLOW_IDL header.idl sample_block.idl feature_frame.idl prediction.idl label_span.idl
    model_update.idl stage_stats.idl loop_event.idl bench_payload.idl)
idlc_generate(TARGET myoflow_schemas_idl FILES ${MYOFLOW_IDL} DEFAULT_EXTENSIBILITY final
              INCLUDES ${CMAKE_CURRENT_SOURCE_DIR})
# idlc's target is an interface with generated sources, which every consumer would compile again
# and which cannot be exported; the descriptors are compiled once, here, into a library that can.
get_target_property(MYOFLOW_IDL_OUTPUTS myoflow_schemas_idl INTERFACE_SOURCES)
add_library(myoflow_schemas STATIC ${MYOFLOW_IDL_OUTPUTS})
add_library(myoflow::schemas ALIAS myoflow_schemas)
add_dependencies(myoflow_schemas myoflow_schemas_idl_generate)
target_link_libraries(myoflow_schemas PUBLIC CycloneDDS::ddsc)
# The generated headers (header.h, sample_block.h, ...) are installed in a folder of their own.
target_include_directories(myoflow_schemas PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/myoflow/idl>)
myoflow_warnings(myoflow_schemas)
myoflow_export(myoflow_schemas schemas)
list(FILTER MYOFLOW_IDL_OUTPUTS INCLUDE REGEX "\\.h$")
install(FILES ${MYOFLOW_IDL_OUTPUTS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/myoflow/idl)
