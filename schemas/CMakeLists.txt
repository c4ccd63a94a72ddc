# Topic types: IDL -> C structs and Cyclone DDS type descriptors (idlc from cyclonedds-tools).
set(MYOFLOW_IDL header.idl sample_block.idl feature_frame.idl prediction.idl label_span.idl
    model_update.idl stage_stats.idl loop_event.idl bench_payload.idl)
idlc_generate(TARGET myoflow_schemas_idl FILES ${MYOFLOW_IDL} DEFAULT_EXTENSIBILITY final
              INCLUDES ${CMAKE_CURRENT_SOURCE_DIR})
add_library(myoflow_schemas INTERFACE)
add_library(myoflow::schemas ALIAS myoflow_schemas)
target_link_libraries(myoflow_schemas INTERFACE myoflow_schemas_idl CycloneDDS::ddsc)
target_include_directories(myoflow_schemas INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
