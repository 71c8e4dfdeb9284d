# The `markerless` tool: a table of commands (markerless.cc), each a thin RunX in <name>_command.cc.
add_library(markerless_commands STATIC
  version_command.cc)
target_link_libraries(markerless_commands
  PUBLIC markerless_io markerless_body markerless_util
  PRIVATE CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)

add_executable(markerless markerless.cc)
target_link_libraries(markerless PRIVATE markerless_commands spdlog::spdlog)
set_target_properties(markerless PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
