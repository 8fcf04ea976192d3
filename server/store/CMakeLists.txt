# The PostGIS landmark store: libpq connection, binary COPY, migrations, landmark queries.
file(GLOB navmark_migration_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/migrations/*.sql)
set(navmark_embedded_migrations ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cc)
add_custom_command(
  OUTPUT ${navmark_embedded_migrations}
  COMMAND ${CMAKE_COMMAND} -DMIGRATIONS_DIR=${PROJECT_SOURCE_DIR}/migrations
          -DOUTPUT=${navmark_embedded_migrations} -P ${PROJECT_SOURCE_DIR}/cmake/EmbedMigrations.cmake
  DEPENDS ${navmark_migration_files} ${PROJECT_SOURCE_DIR}/cmake/EmbedMigrations.cmake
  COMMENT "Embedding SQL migrations")

add_library(navmark_store STATIC
  connection.cc copy_binary.cc migrations.cc landmark_store.cc landmark_writer.cc corrections.cc
  navrank_update.cc observations.cc reference_sources.cc replication.cc server_secrets.cc
  source_offsets.cc tile_queries.cc write_lock.cc
  ${navmark_embedded_migrations})
target_link_libraries(navmark_store PUBLIC navmark_common navmark_digest PostgreSQL::PostgreSQL
  PRIVATE OpenSSL::Crypto)
