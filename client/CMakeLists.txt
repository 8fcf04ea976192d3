# The onboard client (aircraft build: client/ + common/ + features/ + flight/ only; never libpq,
# GDAL or the simulator). Layers, lowest first: match, pose, search, cache, track (one frame's
# fix from the cache), recorder, fusion; the navigator on top owns a flight.
add_subdirectory(match)
add_subdirectory(pose)
add_subdirectory(search)
add_subdirectory(cache)
add_subdirectory(track)
add_subdirectory(recorder)
add_subdirectory(fusion)

add_library(navmark_client STATIC navigator.cc camera_check.cc)
target_link_libraries(navmark_client PUBLIC navmark_client_cache navmark_client_search
  navmark_client_track navmark_client_pose navmark_client_match navmark_client_recorder
  navmark_client_fusion navmark_features navmark_common)

# Live on board (`navmark-onboard fly`): above the navigator.
add_subdirectory(live)
