add_subdirectory(ingest)
add_subdirectory(relay)
add_subdirectory(sink)
