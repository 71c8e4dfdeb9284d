# Fuzz targets for every parser of user files (fuzz_targets.h). Not installed.
#   - fuzz_replay (tests on): CTest runs each target on its seed corpus corpus/<name>/ as
#     fuzz/replay_<name>, and fuzz/corpora checks that every target has one.
#   - fuzz_<name> (-DMARKERLESS_FUZZ=ON, clang; scripts/fuzz.sh): libFuzzer programs.
set(MARKERLESS_FUZZ_TARGETS
  asf amc bvh
  calibration_yaml calibration_json calibration_toml calibration_qualisys calibration_easymocap
  capture_manifest joints_json joints_csv joint_map trc c3d state_csv result_info tracking_log
  body_glb body_gltf makehuman_obj makehuman_mhskel makehuman_mhw makehuman_proxy mesh_import)

add_library(markerless_fuzz_targets STATIC fuzz_targets.cc)
target_link_libraries(markerless_fuzz_targets PUBLIC markerless_io markerless_body PRIVATE fmt::fmt)

if(MARKERLESS_BUILD_TESTS)
  add_executable(fuzz_replay replay_main.cc)
  target_link_libraries(fuzz_replay PRIVATE markerless_fuzz_targets)
  set(corpora "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
  add_test(NAME fuzz/corpora COMMAND fuzz_replay --check-corpora "${corpora}" ${MARKERLESS_FUZZ_TARGETS})
  foreach(name IN LISTS MARKERLESS_FUZZ_TARGETS)
    add_test(NAME fuzz/replay_${name} COMMAND fuzz_replay ${name} "${corpora}/${name}")
    set_tests_properties(fuzz/replay_${name} PROPERTIES TIMEOUT 300)
  endforeach()
endif()

if(MARKERLESS_FUZZ)
  foreach(name IN LISTS MARKERLESS_FUZZ_TARGETS)
    add_executable(fuzz_${name} libfuzzer_main.cc)
    target_compile_definitions(fuzz_${name} PRIVATE MARKERLESS_FUZZ_TARGET="${name}")
    target_link_libraries(fuzz_${name} PRIVATE markerless_fuzz_targets)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/fuzz")
  endforeach()
endif()
