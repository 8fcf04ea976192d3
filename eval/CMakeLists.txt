# Evaluation of runs over simulated flights: the dissertation's metrics, tables and figures.
add_library(navmark_eval STATIC metrics.cc nav_metrics.cc plot.cc figures.cc report.cc)
target_link_libraries(navmark_eval PUBLIC navmark_flight navmark_common ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json)
