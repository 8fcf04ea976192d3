# Unit tests (no database), integration tests (a real PostGIS the harness starts) and
# end-to-end tests of the command line. `ctest` runs them all.
find_package(GTest REQUIRED)
include(GoogleTest)

set(NAVMARK_SAMPLE_DATA_DIR "${PROJECT_SOURCE_DIR}/.navmark/sample-data" CACHE PATH
    "Folder with Debian's r-cran-stars files (scripts/fetch-sample-data.sh fills it)")

add_library(navmark_test_support STATIC support/raster_fixtures.cc)
target_include_directories(navmark_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(navmark_test_support PUBLIC navmark_embedded navmark_ingest GTest::gtest GTest::gmock)

# navmark_test(NAME SOURCES... [DB]) : DB tests get the PostGIS environment's main().
function(navmark_test name)
  cmake_parse_arguments(T "DB" "" "" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  if(T_DB)
    target_sources(${name} PRIVATE support/postgis_env.cc support/postgis_main.cc)
    target_link_libraries(${name} PRIVATE navmark_test_support)
    set(labels integration)
  else()
    target_link_libraries(${name} PRIVATE navmark_test_support GTest::gtest_main)
    set(labels unit)
  endif()
  target_link_libraries(${name} PRIVATE navmark_client)
  # One ctest entry per binary: DB binaries share one cluster across their tests.
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" TIMEOUT 600)
endfunction()

navmark_test(common_tiles_test unit/common/tiles_test.cc)
navmark_test(common_navrank_test unit/common/navrank_test.cc)
navmark_test(common_geodesy_test unit/common/geodesy_test.cc)
navmark_test(common_descriptor_kind_test unit/common/descriptor_kind_test.cc)
navmark_test(client_camera_footprint_test unit/client/camera_footprint_test.cc)
navmark_test(ingest_raster_georef_test unit/server/ingest/raster_georef_test.cc)
target_compile_definitions(ingest_raster_georef_test PRIVATE
  NAVMARK_SAMPLE_DATA_DIR="${NAVMARK_SAMPLE_DATA_DIR}")
navmark_test(ingest_geoid_test unit/server/ingest/geoid_test.cc)
navmark_test(ingest_block_grid_test unit/server/ingest/block_grid_test.cc)
navmark_test(ingest_dem_test unit/server/ingest/dem_test.cc)

navmark_test(store_migrations_test integration/server/store/migrations_test.cc DB)
navmark_test(store_landmark_store_test integration/server/store/landmark_store_test.cc DB)
navmark_test(ingest_ingest_test integration/server/ingest/ingest_test.cc DB)
navmark_test(embedded_cluster_test integration/server/embedded/cluster_test.cc)

add_test(NAME e2e_cli_ingest
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_ingest_test.sh
                 $<TARGET_FILE:navmark> ${NAVMARK_SAMPLE_DATA_DIR} $<TARGET_FILE:navmark-server>)
set_tests_properties(e2e_cli_ingest PROPERTIES LABELS e2e TIMEOUT 600)

navmark_test(service_service_test integration/server/service/service_test.cc
             support/service_fixture.cc DB)
target_link_libraries(service_service_test PRIVATE navmark_service)
navmark_test(client_tile_client_test integration/client/tile_client_test.cc
             support/service_fixture.cc DB)
target_link_libraries(client_tile_client_test PRIVATE navmark_service)
navmark_test(client_tile_cache_test unit/client/tile_cache_test.cc)
navmark_test(e2e_server_kill_test e2e/server_kill_test.cc DB)
target_link_libraries(e2e_server_kill_test PRIVATE navmark_grpc)
target_compile_definitions(e2e_server_kill_test PRIVATE NAVMARK_SERVER_BINARY="$<TARGET_FILE:navmark-server>")
add_dependencies(e2e_server_kill_test navmark-server)
navmark_test(client_scale_filter_test unit/client/scale_filter_test.cc)

# The simulator.
function(navmark_sim_test name)
  navmark_test(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE navmark_sim)
endfunction()
navmark_sim_test(sim_renderer_test unit/sim/renderer_test.cc)
navmark_sim_test(sim_ins_model_test unit/sim/ins_model_test.cc)
navmark_sim_test(sim_trajectory_test unit/sim/trajectory_test.cc)
navmark_sim_test(sim_flight_folder_test unit/sim/flight_folder_test.cc)
navmark_sim_test(sim_world_test unit/sim/world_test.cc)
navmark_test(eval_eval_test unit/eval/eval_test.cc)
target_link_libraries(eval_eval_test PRIVATE navmark_eval)
add_test(NAME e2e_cli_sim
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_sim_test.sh
                 $<TARGET_FILE:navmark> ${NAVMARK_SAMPLE_DATA_DIR})
set_tests_properties(e2e_cli_sim PROPERTIES LABELS e2e TIMEOUT 600)
navmark_sim_test(sim_appearance_test unit/sim/appearance_test.cc)
navmark_test(client_histogram_filter_test unit/client/histogram_filter_test.cc)
navmark_test(client_hamming_knn_test unit/client/hamming_knn_test.cc)
navmark_test(client_binary_ivf_test unit/client/binary_ivf_test.cc)
navmark_test(client_pose_test unit/client/pose/pose_test.cc)
target_link_libraries(client_pose_test PRIVATE navmark_client_pose)
navmark_test(client_flight_journal_test unit/client/flight_journal_test.cc)
navmark_test(client_fine_tracker_test unit/client/pose/fine_tracker_test.cc)
target_link_libraries(client_fine_tracker_test PRIVATE navmark_client_pose navmark_sim)
navmark_test(client_upload_test integration/client/upload_test.cc support/service_fixture.cc DB)
target_link_libraries(client_upload_test PRIVATE navmark_service)
navmark_test(client_wide_area_search_test unit/client/wide_area_search_test.cc)
target_link_libraries(client_wide_area_search_test PRIVATE navmark_client_pose navmark_sim)
