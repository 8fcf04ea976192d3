# Unit tests (no database), integration tests (a real PostGIS the harness starts) and
# end-to-end tests of the command line. `ctest` runs them all. With NAVMARK_ONBOARD_ONLY only
# the aircraft side's tests are built: they need no GDAL, libpq or simulator.
find_package(GTest REQUIRED)
include(GoogleTest)

set(NAVMARK_SAMPLE_DATA_DIR "${PROJECT_SOURCE_DIR}/.navmark/sample-data" CACHE PATH
    "Folder with Debian's r-cran-stars files (scripts/fetch-sample-data.sh fills it)")

# Test inputs of the aircraft side (a texture, temporary folders): OpenCV only.
add_library(navmark_test_files STATIC support/test_files.cc)
target_include_directories(navmark_test_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(navmark_test_files PUBLIC opencv_core opencv_imgproc GTest::gtest GTest::gmock)
target_include_directories(navmark_test_files SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# A test's time limit: a sanitized build runs 2-3x slower, and its limit says so, so a hang
# still fails but a slow, correct run does not.
if(NAVMARK_SANITIZE)
  set(NAVMARK_TEST_TIMEOUT 1200)
else()
  set(NAVMARK_TEST_TIMEOUT 600)
endif()

# navmark_test(NAME SOURCES... [DB] [LIBS libs...]): DB tests get the PostGIS environment's
# main() and share one cluster across their tests (one ctest entry per binary).
function(navmark_test name)
  cmake_parse_arguments(T "DB" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE navmark_test_files ${T_LIBS})
  if(T_DB)
    target_sources(${name} PRIVATE support/postgis_env.cc support/postgis_main.cc)
    target_link_libraries(${name} PRIVATE navmark_test_support)
    set(labels integration)
  else()
    target_link_libraries(${name} PRIVATE GTest::gtest_main)
    set(labels unit)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" TIMEOUT ${NAVMARK_TEST_TIMEOUT})
endfunction()

# The aircraft side: common, features, flight, client, navmark-onboard.
navmark_test(common_tiles_test unit/common/tiles_test.cc LIBS navmark_common)
navmark_test(common_region_test unit/common/region_test.cc LIBS navmark_common)
navmark_test(common_navrank_test unit/common/navrank_test.cc LIBS navmark_common)
navmark_test(common_ins_sample_test unit/common/ins_sample_test.cc LIBS navmark_common)
navmark_test(common_geodesy_test unit/common/geodesy_test.cc LIBS navmark_common)
navmark_test(common_descriptor_kind_test unit/common/descriptor_kind_test.cc LIBS navmark_common)
navmark_test(common_camera_footprint_test unit/common/camera_footprint_test.cc LIBS navmark_common)
navmark_test(common_progress_test unit/common/progress_test.cc LIBS navmark_common)
navmark_test(features_feature_detector_test unit/features/feature_detector_test.cc
             LIBS navmark_features)
navmark_test(features_template_patch_test unit/features/template_patch_test.cc
             LIBS navmark_features navmark_test_files)
navmark_test(features_orientation_tensor_test unit/features/orientation_tensor_test.cc
             LIBS navmark_features)
navmark_test(flight_flight_folder_test unit/flight/flight_folder_test.cc LIBS navmark_flight)
navmark_test(flight_run_folder_test unit/flight/run_folder_test.cc LIBS navmark_flight)
navmark_test(client_tile_cache_test unit/client/cache/tile_cache_test.cc LIBS navmark_client_cache)
navmark_test(client_server_channel_test unit/client/cache/server_channel_test.cc
  LIBS navmark_client_cache)
navmark_test(client_cached_landmarks_test unit/client/cache/cached_landmarks_test.cc
             LIBS navmark_client_cache)
navmark_test(client_scale_filter_test unit/client/match/scale_filter_test.cc
             LIBS navmark_client_match)
navmark_test(client_hamming_knn_test unit/client/match/hamming_knn_test.cc
             LIBS navmark_client_match)
navmark_test(client_template_matcher_test unit/client/match/template_matcher_test.cc
             LIBS navmark_client_match)
navmark_test(client_likelihood_test unit/client/search/likelihood_test.cc LIBS navmark_client_search)
navmark_test(client_histogram_filter_test unit/client/search/histogram_filter_test.cc
             LIBS navmark_client_search)
navmark_test(client_binary_ivf_test unit/client/search/binary_ivf_test.cc LIBS navmark_client_search)
navmark_test(client_pose_test unit/client/pose/pose_test.cc LIBS navmark_client_pose)
navmark_test(client_pose_prior_pose_test unit/client/pose/prior_pose_test.cc LIBS navmark_client_pose)
navmark_test(client_flight_journal_test unit/client/recorder/flight_journal_test.cc
             LIBS navmark_client_recorder xxhash)
navmark_test(client_ins_error_filter_test unit/client/fusion/ins_error_filter_test.cc
             LIBS navmark_client_fusion)
navmark_test(client_multiple_model_filter_test unit/client/fusion/multiple_model_filter_test.cc
             LIBS navmark_client_fusion)
# Live on board: NMEA, the INS's lines, frames as they appear.
navmark_test(client_live_nmea_test unit/client/live/nmea_test.cc LIBS navmark_client_live)
navmark_test(client_live_ins_line_test unit/client/live/ins_line_test.cc LIBS navmark_client_live)
navmark_test(client_live_ins_buffer_test unit/client/live/ins_buffer_test.cc
             LIBS navmark_client_live)
navmark_test(client_live_frame_folder_test unit/client/live/frame_folder_test.cc
             LIBS navmark_client_live)
navmark_test(client_live_nmea_solution_test unit/client/live/nmea_solution_test.cc
             LIBS navmark_client_live)
navmark_test(client_live_ins_link_test unit/client/live/ins_link_test.cc LIBS navmark_client_live)
navmark_test(client_live_video_camera_test unit/client/live/video_camera_test.cc
             LIBS navmark_client_camera opencv_videoio)
navmark_test(e2e_camera_grabber_test e2e/camera_grabber_test.cc
             LIBS navmark_flight opencv_videoio opencv_imgproc)
target_compile_definitions(e2e_camera_grabber_test PRIVATE NAVMARK_CAMERA_BINARY="$<TARGET_FILE:navmark-camera>")
add_dependencies(e2e_camera_grabber_test navmark-camera)
set_tests_properties(e2e_camera_grabber_test PROPERTIES LABELS e2e)
# A world seen as crops of one image, for the navigator's tests without the simulator.
add_library(navmark_test_crop_world STATIC support/crop_world.cc)
target_link_libraries(navmark_test_crop_world PUBLIC navmark_test_files navmark_client)
navmark_test(client_navigator_test unit/client/navigator_test.cc LIBS navmark_test_crop_world)
navmark_test(client_camera_check_test unit/client/camera_check_test.cc LIBS navmark_client)
navmark_test(client_template_search_test unit/client/search/template_search_test.cc
             LIBS navmark_test_crop_world)
navmark_test(client_navigator_template_search_test unit/client/navigator_template_search_test.cc
             LIBS navmark_test_crop_world)
# A textured plane seen at any pose, for fine tracking's tests without the simulator.
add_library(navmark_test_plane_world STATIC support/plane_world.cc)
target_link_libraries(navmark_test_plane_world PUBLIC navmark_test_files navmark_common
  opencv_imgproc)
# Its per-pixel rays at -O0 under the sanitizers took the template tracker's test 136 s.
navmark_optimize_when_sanitized(navmark_test_plane_world)
navmark_test(client_fine_tracker_test unit/client/track/fine_tracker_test.cc
             LIBS navmark_client_track navmark_test_plane_world)
navmark_test(client_template_tracker_test unit/client/track/template_tracker_test.cc
             LIBS navmark_client_track navmark_test_plane_world)
navmark_test(client_landmark_residuals_test unit/client/track/landmark_residuals_test.cc
             LIBS navmark_client_track)
navmark_test(client_wide_area_search_test unit/client/search/wide_area_search_test.cc
             LIBS navmark_client_search navmark_client_track navmark_test_plane_world)
# The layout's include rules on the sources (docs/architecture.md).
add_test(NAME e2e_include_rules
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/include_rules_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_include_rules PROPERTIES LABELS e2e TIMEOUT 60)
add_test(NAME e2e_onboard_deps
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/onboard_deps_test.sh
                 $<TARGET_FILE:navmark-onboard>)
set_tests_properties(e2e_onboard_deps PROPERTIES LABELS e2e TIMEOUT 60)

if(NAVMARK_ONBOARD_ONLY)
  # The tests that exercise tracking and the search on board load no GDAL either (OpenCV's
  # imgcodecs would bring it): what they test is what the aircraft runs.
  add_test(NAME e2e_onboard_tests_deps
           COMMAND bash -c "for b in \"$@\"; do ! ldd \"$b\" | grep -E 'libgdal|libproj|libpq' || { echo \"$b links GDAL, PROJ or libpq\"; exit 1; }; done"
                   _ $<TARGET_FILE:client_fine_tracker_test> $<TARGET_FILE:client_template_tracker_test>
                   $<TARGET_FILE:client_wide_area_search_test> $<TARGET_FILE:client_navigator_test>)
  set_tests_properties(e2e_onboard_tests_deps PROPERTIES LABELS e2e TIMEOUT 60)
  return()
endif()

# The server is the store and the wire: no GDAL or PROJ in what it loads (docs/architecture.md).
add_test(NAME e2e_server_deps
         COMMAND bash -c "libs=$(ldd \"$1\") || exit 1; echo \"$libs\" | grep -c libgrpc >/dev/null || exit 1; ! echo \"$libs\" | grep -E 'libgdal|libproj'"
                 _ $<TARGET_FILE:navmark-server>)
set_tests_properties(e2e_server_deps PROPERTIES LABELS e2e TIMEOUT 60)
# The README's and docs/'s links, and their commands' flags against the real --help.
add_test(NAME e2e_docs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/docs_test.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:navmark> $<TARGET_FILE:navmark-onboard>)
set_tests_properties(e2e_docs PROPERTIES LABELS e2e TIMEOUT 120)
# The docs' runnable blocks, run (README's tour, then the pages that go on from it).
add_test(NAME e2e_docs_run
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/docs_run_test.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE_DIR:navmark> ${NAVMARK_SAMPLE_DATA_DIR})
set_tests_properties(e2e_docs_run PROPERTIES LABELS e2e TIMEOUT ${NAVMARK_TEST_TIMEOUT})

# The ground side: GeoTIFF fixtures, the embedded cluster, the service fixture.
add_library(navmark_test_support STATIC support/raster_fixtures.cc support/tcp_proxy.cc)
target_link_libraries(navmark_test_support PUBLIC navmark_test_files navmark_embedded GDAL::GDAL)
# A synthetic orthoimage ingested, for the tests that break a store holding landmarks.
add_library(navmark_test_ingest STATIC support/synthetic_ingest.cc)
target_link_libraries(navmark_test_ingest PUBLIC navmark_test_support navmark_ingest)

navmark_test(common_tiles_proj_test unit/common/tiles_proj_test.cc LIBS navmark_common PROJ::proj)
navmark_test(geodata_raster_georef_test unit/geodata/raster_georef_test.cc
             LIBS navmark_geodata navmark_test_support)
target_compile_definitions(geodata_raster_georef_test PRIVATE
  NAVMARK_SAMPLE_DATA_DIR="${NAVMARK_SAMPLE_DATA_DIR}")
navmark_test(geodata_geoid_test unit/geodata/geoid_test.cc LIBS navmark_geodata)
navmark_test(geodata_dem_test unit/geodata/dem_test.cc LIBS navmark_geodata navmark_test_support)
navmark_test(ingest_block_grid_test unit/server/ingest/block_grid_test.cc LIBS navmark_ingest)
# Synthetic calibration flights, for the calibration's test and benchmark.
add_library(navmark_test_calibration STATIC support/calibration_flight.cc)
target_include_directories(navmark_test_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(navmark_test_calibration PUBLIC navmark_calib navmark_common)
navmark_test(calib_calibrate_camera_test unit/calib/calibrate_camera_test.cc
             LIBS navmark_calib navmark_test_calibration)
navmark_test(calib_calibration_flight_test unit/calib/calibration_flight_test.cc LIBS navmark_calib)

navmark_test(store_connection_test integration/server/store/connection_test.cc DB)
navmark_test(store_migrations_test integration/server/store/migrations_test.cc DB)
navmark_test(store_landmark_store_test integration/server/store/landmark_store_test.cc DB)
navmark_test(store_partitions_test integration/server/store/partitions_test.cc DB)
navmark_test(store_landmark_writer_test integration/server/store/landmark_writer_test.cc DB)
navmark_test(ingest_ingest_test integration/server/ingest/ingest_test.cc DB LIBS navmark_ingest)
navmark_test(compare_test unit/server/compare/template_offset_test.cc
             unit/server/compare/source_consensus_test.cc
             LIBS navmark_compare)
navmark_test(compare_source_comparison_test integration/server/compare/source_comparison_test.cc
             DB LIBS navmark_compare navmark_ingest)
navmark_test(embedded_cluster_test integration/server/embedded/cluster_test.cc
             LIBS navmark_test_support)

# The experiment scripts' shared option parsing (scripts/experiment_lib.sh).
add_test(NAME e2e_experiment_options
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/experiment_options_test.sh
                 ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:navmark>)
set_tests_properties(e2e_experiment_options PROPERTIES LABELS e2e TIMEOUT 60)

add_test(NAME e2e_cli_ingest
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_ingest_test.sh
                 $<TARGET_FILE:navmark> ${NAVMARK_SAMPLE_DATA_DIR} $<TARGET_FILE:navmark-server>)
set_tests_properties(e2e_cli_ingest PROPERTIES LABELS e2e TIMEOUT ${NAVMARK_TEST_TIMEOUT})

# The image ships release binaries; sanitized ones also need the sanitizers' runtimes.
if(NOT NAVMARK_SANITIZE)
  add_test(NAME e2e_docker_runtime_deps
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/docker_runtime_deps_test.sh
                   ${PROJECT_SOURCE_DIR} $<TARGET_FILE:navmark> $<TARGET_FILE:navmark-server>)
  set_tests_properties(e2e_docker_runtime_deps PROPERTIES LABELS e2e TIMEOUT 60)
endif()

navmark_test(service_service_test integration/server/service/service_test.cc
             support/service_fixture.cc DB LIBS navmark_service navmark_ingest)
navmark_test(service_grpc_status_test unit/server/service/grpc_status_test.cc LIBS navmark_service)
navmark_test(service_request_checks_test unit/server/service/request_checks_test.cc
  LIBS navmark_service)
navmark_test(service_tile_reply_cache_test unit/server/service/tile_reply_cache_test.cc
  LIBS navmark_service)
navmark_test(service_hostile_input_test integration/server/service/hostile_input_test.cc
             support/service_fixture.cc DB LIBS navmark_service navmark_ingest)
navmark_test(service_read_replicas_test integration/server/service/read_replicas_test.cc
             support/service_fixture.cc DB LIBS navmark_service navmark_ingest navmark_embedded)
navmark_test(client_tile_client_test integration/client/cache/tile_client_test.cc
             support/service_fixture.cc DB LIBS navmark_service navmark_ingest navmark_client_cache)
navmark_test(e2e_server_kill_test e2e/server_kill_test.cc DB LIBS navmark_grpc navmark_ingest
             navmark_client_cache)
target_compile_definitions(e2e_server_kill_test PRIVATE NAVMARK_SERVER_BINARY="$<TARGET_FILE:navmark-server>")
add_dependencies(e2e_server_kill_test navmark-server)
navmark_test(e2e_postgres_kill_test e2e/postgres_kill_test.cc
             LIBS navmark_grpc navmark_test_ingest)
target_compile_definitions(e2e_postgres_kill_test PRIVATE NAVMARK_SERVER_BINARY="$<TARGET_FILE:navmark-server>")
add_dependencies(e2e_postgres_kill_test navmark-server)
set_tests_properties(e2e_postgres_kill_test PROPERTIES LABELS e2e)
# Patroni + etcd: the primary killed, hung and cut off under load (issue 35).
navmark_test(e2e_failover_test e2e/failover_test.cc
             LIBS navmark_grpc navmark_test_ingest)
target_compile_definitions(e2e_failover_test PRIVATE NAVMARK_SERVER_BINARY="$<TARGET_FILE:navmark-server>")
add_dependencies(e2e_failover_test navmark-server)
# Alone: its three PostgreSQL, Patroni and etcd under load would starve the real-time tests
# (e2e_cli_live missed its INS samples under ASan beside it once).
set_tests_properties(e2e_failover_test PROPERTIES LABELS e2e COST 45 RUN_SERIAL TRUE)
navmark_test(client_upload_test integration/client/recorder/upload_test.cc support/service_fixture.cc
             DB LIBS navmark_service navmark_ingest navmark_client_recorder)

# The simulator, and the onboard tests that fly over its rendered frames.
navmark_test(sim_renderer_test unit/sim/renderer_test.cc LIBS navmark_sim navmark_test_support)
navmark_test(sim_ins_model_test unit/sim/ins_model_test.cc LIBS navmark_sim)
navmark_test(sim_trajectory_test unit/sim/trajectory_test.cc LIBS navmark_sim navmark_test_support)
navmark_test(sim_world_test unit/sim/world_test.cc LIBS navmark_sim navmark_test_support)
navmark_test(sim_appearance_test unit/sim/appearance_test.cc LIBS navmark_sim)
navmark_test(eval_eval_test unit/eval/eval_test.cc LIBS navmark_eval)
navmark_test(plan_coverage_test unit/plan/coverage_test.cc LIBS navmark_plan GDAL::GDAL
             opencv_imgcodecs)
add_test(NAME e2e_cli_sim
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_sim_test.sh
                 $<TARGET_FILE:navmark> ${NAVMARK_SAMPLE_DATA_DIR})
set_tests_properties(e2e_cli_sim PROPERTIES LABELS e2e TIMEOUT ${NAVMARK_TEST_TIMEOUT})

# Live on board: replay into fly at real time (fixes equal offline locate's) and 4x (frames
# dropped and counted), gpsd reading the NMEA, bad input (scripts/setup.sh fetches gpspipe).
add_test(NAME e2e_cli_live
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_live_test.sh $<TARGET_FILE:navmark>
                 $<TARGET_FILE:navmark-onboard> $<TARGET_FILE:navmark-server>
                 ${NAVMARK_SAMPLE_DATA_DIR} ${PROJECT_SOURCE_DIR}/.navmark/tools/gpspipe)
set_tests_properties(e2e_cli_live PROPERTIES LABELS e2e TIMEOUT ${NAVMARK_TEST_TIMEOUT})

# The longest tests start first (ctest orders by COST when it has no timings of its own, as in a
# fresh clone), so two long ones do not end up last, side by side (seconds in a release build; e2e_cli_ingest by its time under ASan).
set_tests_properties(e2e_server_kill_test PROPERTIES COST 44)
set_tests_properties(e2e_cli_live PROPERTIES COST 40)  # 60 s release, 75 s under ASan: real time
set_tests_properties(e2e_docs_run PROPERTIES COST 20)
set_tests_properties(service_hostile_input_test PROPERTIES COST 27)
set_tests_properties(ingest_ingest_test PROPERTIES COST 27)
set_tests_properties(e2e_cli_ingest PROPERTIES COST 60)  # 205 s under ASan: the longest there
set_tests_properties(e2e_postgres_kill_test PROPERTIES COST 23)
set_tests_properties(service_read_replicas_test PROPERTIES COST 22)
set_tests_properties(service_service_test PROPERTIES COST 19)
