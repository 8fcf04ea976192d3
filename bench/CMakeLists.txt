# Benchmarks: not part of the test suite. Each prints its figures beside a baseline measured
# in the same run.
add_library(navmark_bench_support STATIC bench_support.cc bench_texture.cc)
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
target_link_libraries(bench_fine_tracking PRIVATE navmark_bench_support navmark_client_pose navmark_sim
  CLI11::CLI11)
