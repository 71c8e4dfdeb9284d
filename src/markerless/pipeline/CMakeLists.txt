# The pipeline layer: the work a command does in several steps (read a capture, get masks, build
# the body, track, evaluate, write the result), run the same way by the CLI (exe/), the demo and
# the experiment. Option values (frame ranges, sizes), motion inputs, mask sources, the tracker's
# initial state, and one <name> pipeline per command.
markerless_add_library(pipeline
  SOURCES
    option_values.cc
    motion_input.cc
    body_tools.cc
    convert.cc
    mask_source.cc
    initial_state.cc
    body_fit_pipeline.cc
    tracking_pipeline.cc
    segment_pipeline.cc
    synth_pipeline.cc
    eval_pipeline.cc
    export_pipeline.cc
    import_pipeline.cc
    points_overlay_pipeline.cc
    view_pipeline.cc
    overlay_pipeline.cc
    experiment.cc
    demo.cc
  PUBLIC_LINK markerless_eval markerless_track markerless_synth markerless_segment markerless_io
    markerless_render markerless_camera markerless_image markerless_body markerless_util
  PRIVATE_LINK spdlog::spdlog nlohmann_json::nlohmann_json)

include("${PROJECT_SOURCE_DIR}/src/markerless/viewer/Viewer.cmake")
target_sources(markerless_pipeline PRIVATE "${MARKERLESS_VIEWER_BUNDLE_CC}")

markerless_add_test(pipeline option_values_test SOURCES option_values_test.cc LINK markerless_pipeline)
markerless_add_test(pipeline convert_test SOURCES convert_test.cc LINK markerless_pipeline)
markerless_add_test(pipeline export_pipeline_test SOURCES export_pipeline_test.cc LINK markerless_pipeline markerless_synth_testing nlohmann_json::nlohmann_json)
markerless_add_test(pipeline import_pipeline_test SOURCES import_pipeline_test.cc LINK markerless_pipeline)
markerless_add_test(pipeline video_round_trip_test SOURCES video_round_trip_test.cc LINK markerless_pipeline markerless_synth_testing)
markerless_add_test(pipeline body_tools_test SOURCES body_tools_test.cc LINK markerless_pipeline nlohmann_json::nlohmann_json)
markerless_add_test(pipeline demo_test SOURCES demo_test.cc LINK markerless_pipeline nlohmann_json::nlohmann_json)
markerless_add_test(pipeline synth_pipeline_test SOURCES synth_pipeline_test.cc LINK markerless_pipeline)
markerless_add_test(pipeline segment_pipeline_test SOURCES segment_pipeline_test.cc LINK markerless_pipeline markerless_synth_testing)
markerless_add_test(pipeline eval_pipeline_test SOURCES eval_pipeline_test.cc LINK markerless_pipeline markerless_synth_testing nlohmann_json::nlohmann_json)
markerless_add_test(pipeline overlay_pipeline_test SOURCES overlay_pipeline_test.cc LINK markerless_pipeline markerless_synth_testing)
markerless_add_test(pipeline tracking_pipeline_test SOURCES tracking_pipeline_test.cc LINK markerless_pipeline markerless_synth_testing)
markerless_add_test(pipeline body_fit_pipeline_test SOURCES body_fit_pipeline_test.cc LINK markerless_pipeline markerless_synth_testing)
markerless_add_test(pipeline experiment_test SOURCES experiment_test.cc LINK markerless_pipeline)
markerless_add_test(pipeline points_overlay_pipeline_test SOURCES points_overlay_pipeline_test.cc LINK markerless_pipeline)
if(TARGET pipeline_points_overlay_pipeline_test)
  target_compile_definitions(pipeline_points_overlay_pipeline_test PRIVATE
    MARKERLESS_TESTDATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
endif()
# The viewer page in headless Chromium (Debian's chromium package,
# scripts/install_dependencies.sh --tests).
if(MARKERLESS_BUILD_TESTS)
  find_program(MARKERLESS_CHROMIUM NAMES chromium chromium-browser)
  if(NOT MARKERLESS_CHROMIUM)
    message(FATAL_ERROR "chromium is needed for the viewer's test: run "
                        "scripts/install_dependencies.sh --tests")
  endif()
  markerless_add_test(pipeline view_pipeline_test SOURCES view_pipeline_test.cc LINK markerless_pipeline markerless_synth_testing nlohmann_json::nlohmann_json)
  target_compile_definitions(pipeline_view_pipeline_test PRIVATE MARKERLESS_CHROMIUM="${MARKERLESS_CHROMIUM}")
endif()
