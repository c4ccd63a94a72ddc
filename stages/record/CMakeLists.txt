# myoflow::record — recording segments (format, writer, reader, export); myoflow-record, the
# stage that records any set of topics (docs/record.md).
add_library(myoflow_record src/writer.cpp src/reader.cpp src/segments.cpp src/export.cpp src/stage_params.cpp)
add_library(myoflow::record ALIAS myoflow_record)
myoflow_export(myoflow_record record)
target_link_libraries(myoflow_record PUBLIC myoflow::schemas myoflow::runtime)
myoflow_warnings(myoflow_record)

add_executable(myoflow-record main.cpp)
target_link_libraries(myoflow-record PRIVATE myoflow::record myoflow::runtime)
myoflow_warnings(myoflow-record)
