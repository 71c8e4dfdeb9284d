# The `markerless` tool: a table of commands (markerless.cc), each a thin RunX in <name>_command.cc
# that maps flags (the shared ones from cli_options.h) onto a pipeline's options.
add_library(markerless_commands STATIC
  commands.cc
  cli_options.cc
  version_command.cc
  convert_command.cc
  body_command.cc
  info_command.cc
  pose_command.cc
  demo_command.cc
  synth_command.cc
  segment_command.cc
  track_command.cc
  fit_body_command.cc
  eval_command.cc
  export_command.cc
  import_command.cc
  view_command.cc
  overlay_command.cc
  experiment_command.cc)
target_link_libraries(markerless_commands
  PUBLIC markerless_pipeline
  PRIVATE CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
# CLI11 is header-only (~7 s per file): a unity build parses it once per batch.
set_target_properties(markerless_commands PROPERTIES UNITY_BUILD ${MARKERLESS_UNITY_BUILD})

add_executable(markerless markerless.cc)
target_link_libraries(markerless PRIVATE markerless_commands spdlog::spdlog)
set_target_properties(markerless PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

# Flag parsing only: the shared grammar, help texts, bad flags, the overwrite rule per command.
markerless_add_test(exe commands_test SOURCES commands_test.cc LINK markerless_commands markerless_synth_testing)

# The real binary on a table of bad inputs: exit codes and messages (commands.h kExit*).
markerless_add_test(exe markerless_binary_test SOURCES markerless_binary_test.cc
  LINK markerless_synth_testing markerless_util)
if(TARGET exe_markerless_binary_test)
  target_compile_definitions(exe_markerless_binary_test PRIVATE
    MARKERLESS_BINARY="$<TARGET_FILE:markerless>")
  add_dependencies(exe_markerless_binary_test markerless)
endif()
