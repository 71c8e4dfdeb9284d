# The `markerless` tool: a table of commands (markerless.cc), each a thin RunX in <name>_command.cc.
add_library(markerless_commands STATIC
  version_command.cc
  convert_command.cc
  body_commands.cc
  body_command.cc
  info_command.cc
  pose_command.cc
  demo_command.cc
  synth_command.cc
  segment_command.cc
  track_command.cc
  eval_command.cc
  overlay_command.cc
  experiment_command.cc)
target_link_libraries(markerless_commands
  PUBLIC markerless_eval markerless_track markerless_synth markerless_segment markerless_io markerless_render markerless_camera markerless_image markerless_body
    markerless_util
  PRIVATE CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)

add_executable(markerless markerless.cc)
target_link_libraries(markerless PRIVATE markerless_commands spdlog::spdlog)
set_target_properties(markerless PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

markerless_add_test(exe convert_command_test SOURCES convert_command_test.cc LINK markerless_commands)
markerless_add_test(exe body_commands_test SOURCES body_commands_test.cc LINK markerless_commands nlohmann_json::nlohmann_json)
markerless_add_test(exe synth_command_test SOURCES synth_command_test.cc LINK markerless_commands)
markerless_add_test(exe segment_command_test SOURCES segment_command_test.cc LINK markerless_commands markerless_synth_testing)
markerless_add_test(exe eval_command_test SOURCES eval_command_test.cc LINK markerless_commands markerless_synth_testing nlohmann_json::nlohmann_json)
markerless_add_test(exe overlay_command_test SOURCES overlay_command_test.cc LINK markerless_commands markerless_synth_testing)
markerless_add_test(exe track_command_test SOURCES track_command_test.cc LINK markerless_commands markerless_synth_testing)
