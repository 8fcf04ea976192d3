# The flight recorder (eq. 75-79) and its post-flight upload.
add_library(navmark_client_recorder STATIC flight_journal.cc upload.cc)
target_link_libraries(navmark_client_recorder PUBLIC navmark_common navmark_grpc PRIVATE xxhash)
