# Benchmarks: not part of the test suite. Each prints its figures beside a baseline measured
# in the same run.
add_library(navmark_bench_support STATIC bench_support.cc bench_texture.cc bench_features.cc)
target_include_directories(navmark_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(navmark_bench_support PUBLIC navmark_embedded GDAL::GDAL ${OpenCV_LIBS})
target_include_directories(navmark_bench_support SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

add_executable(bench_ingest bench_ingest.cc)
target_link_libraries(bench_ingest PRIVATE navmark_bench_support navmark_ingest CLI11::CLI11)
add_executable(bench_store_queries bench_store_queries.cc)
target_link_libraries(bench_store_queries PRIVATE navmark_bench_support CLI11::CLI11)
add_executable(bench_service bench_service.cc)
target_link_libraries(bench_service PRIVATE navmark_bench_support navmark_service navmark_client CLI11::CLI11)
add_executable(bench_render bench_render.cc)
target_link_libraries(bench_render PRIVATE navmark_bench_support navmark_sim CLI11::CLI11)
add_executable(bench_fine_tracking bench_fine_tracking.cc)
target_link_libraries(bench_fine_tracking PRIVATE navmark_bench_support navmark_client_track navmark_sim
  CLI11::CLI11)
add_executable(bench_template_tracking bench_template_tracking.cc)
target_link_libraries(bench_template_tracking PRIVATE navmark_bench_support navmark_client_track
  navmark_sim CLI11::CLI11)
# The synthetic calibration flights are the tests' (built with the tests).
if(TARGET navmark_test_calibration)
  add_executable(bench_calibration bench_calibration.cc)
  target_link_libraries(bench_calibration PRIVATE navmark_test_calibration CLI11::CLI11)
endif()
add_executable(bench_search_index bench_search_index.cc)
# FLANN's headers compress saved indexes with LZ4.
target_link_libraries(bench_search_index PRIVATE navmark_bench_support navmark_client navmark_ingest lz4
  CLI11::CLI11)
# FAISS's binary IVF is one of the indexes compared (not used by NavMark itself).
find_package(OpenMP QUIET)
if(OpenMP_CXX_FOUND)
  find_package(faiss CONFIG QUIET)
endif()
if(faiss_FOUND)
  target_compile_definitions(bench_search_index PRIVATE NAVMARK_HAVE_FAISS)
  target_link_libraries(bench_search_index PRIVATE faiss)
endif()
add_executable(bench_wide_area bench_wide_area.cc)
target_link_libraries(bench_wide_area PRIVATE navmark_bench_support navmark_client navmark_ingest navmark_sim
  CLI11::CLI11)
add_executable(bench_uploads bench_uploads.cc)
target_link_libraries(bench_uploads PRIVATE navmark_bench_support CLI11::CLI11)
add_executable(bench_navigation_filter bench_navigation_filter.cc)
target_link_libraries(bench_navigation_filter PRIVATE navmark_client_fusion CLI11::CLI11)
