# navmark-server and its libraries: the PostGIS store, the embedded cluster, ingestion.
add_subdirectory(store)
add_subdirectory(embedded)
add_subdirectory(ingest)
add_subdirectory(compare)
add_subdirectory(service)
