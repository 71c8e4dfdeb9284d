# Tracking: per-frame observations (masks at the tracking resolution, edge distance transforms),
# the silhouette + contour energy and the annealed particle filter (the result folder is io/tracking_result.h).
# No OpenCV here (headers or sources): masks arrive as BitMask / GrayImage.
markerless_add_library(track
  SOURCES
    distance_transform.cc
    observation.cc
    energy.cc
    incremental_energy.cc
    annealing.cc
    part_diagnostics.cc
    state_corruption.cc
    start_poses.cc
    tracker.cc
    body_fit.cc
  PUBLIC_LINK markerless_render markerless_camera markerless_body markerless_image
    markerless_util
  PRIVATE_LINK spdlog::spdlog nlohmann_json::nlohmann_json)
markerless_add_test(track annealing_test SOURCES annealing_test.cc LINK markerless_track)

markerless_add_test(track distance_transform_test SOURCES distance_transform_test.cc LINK markerless_track markerless_allocation_counter)
markerless_add_test(track observation_test SOURCES observation_test.cc LINK markerless_track markerless_allocation_counter)
markerless_add_test(track energy_test SOURCES energy_test.cc LINK markerless_track markerless_allocation_counter)
markerless_add_test(track incremental_energy_test SOURCES incremental_energy_test.cc LINK markerless_track)
markerless_add_benchmark(track energy_benchmark SOURCES energy_benchmark.cc LINK markerless_track markerless_io)
markerless_add_test(track tracker_test SOURCES tracker_test.cc LINK markerless_track)
markerless_add_benchmark(track tracker_benchmark SOURCES tracker_benchmark.cc LINK markerless_track markerless_io)
markerless_add_test(track body_fit_test SOURCES body_fit_test.cc LINK markerless_track)
markerless_add_test(track part_diagnostics_test SOURCES part_diagnostics_test.cc LINK markerless_track)
markerless_add_test(track state_corruption_test SOURCES state_corruption_test.cc LINK markerless_track)
markerless_add_test(track start_poses_test SOURCES start_poses_test.cc LINK markerless_track)
