# Evaluation against ground truth (joint errors, orientation errors, plots through gnuplot) and
# visual overlays of tracking results on the camera images.
markerless_add_library(eval
  SOURCES
    evaluation.cc
    plots.cc
    overlay.cc
  PUBLIC_LINK markerless_track markerless_io markerless_render markerless_camera markerless_body
    markerless_image markerless_util
  PRIVATE_LINK opencv::imgproc opencv::core spdlog::spdlog nlohmann_json::nlohmann_json)

markerless_add_test(eval overlay_test SOURCES overlay_test.cc LINK markerless_eval markerless_synth_testing)

markerless_add_test(eval evaluation_test SOURCES evaluation_test.cc LINK markerless_eval nlohmann_json::nlohmann_json)
markerless_add_test(eval plots_test SOURCES plots_test.cc LINK markerless_eval markerless_image)
