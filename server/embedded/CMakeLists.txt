# The embedded PostgreSQL + PostGIS cluster that NavMark runs in a folder of its own.
add_library(navmark_embedded STATIC process.cc account.cc cluster.cc ha_cluster.cc)
target_link_libraries(navmark_embedded PUBLIC navmark_store)
