# File formats. Depends on body, camera and image only. nlohmann_json is public: json_reader.h
# includes <nlohmann/json_fwd.hpp>.
markerless_add_library(io
  SOURCES
    text_reader.cc
    json_reader.cc
    joint_map_file.cc
    asf_amc.cc
    bvh.cc
    motion_io.cc
    makehuman.cc
    mesh_io.cc
    body_file.cc
    body_source.cc
    trc.cc
    c3d.cc
    result_exports.cc
    toml_reader.cc
    calibration_io.cc
    capture.cc
    tracking_result.cc
  PUBLIC_LINK markerless_body markerless_camera markerless_image nlohmann_json::nlohmann_json
  PRIVATE_LINK assimp::assimp opencv::core yaml-cpp)
target_include_directories(markerless_io PRIVATE "${TOMLPLUSPLUS_INCLUDE_DIR}")
# toml++'s configuration macros (TOML_HEADER_ONLY, ...) stay in their own translation unit.
set_source_files_properties(toml_reader.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

markerless_add_test(io text_reader_test SOURCES text_reader_test.cc LINK markerless_io)
markerless_add_test(io mesh_io_test SOURCES mesh_io_test.cc LINK markerless_io)
markerless_add_test(io body_file_test SOURCES body_file_test.cc LINK markerless_io assimp::assimp nlohmann_json::nlohmann_json)
markerless_add_test(io bvh_test SOURCES bvh_test.cc LINK markerless_io)
markerless_add_test(io motion_io_test SOURCES motion_io_test.cc LINK markerless_io)
markerless_add_test(io asf_amc_test SOURCES asf_amc_test.cc LINK markerless_io)
markerless_add_test(io makehuman_test SOURCES makehuman_test.cc LINK markerless_io)
markerless_add_test(io joint_map_file_test SOURCES joint_map_file_test.cc LINK markerless_io markerless_body)
markerless_add_test(io rigged_skin_test SOURCES rigged_skin_test.cc LINK markerless_io nlohmann_json::nlohmann_json)
markerless_add_test(io trc_test SOURCES trc_test.cc LINK markerless_io)
markerless_add_test(io toml_reader_test SOURCES toml_reader_test.cc LINK markerless_io)
markerless_add_test(io calibration_io_test SOURCES calibration_io_test.cc LINK markerless_io opencv::calib3d opencv::core)
markerless_add_test(io capture_test SOURCES capture_test.cc LINK markerless_io)
markerless_add_test(io json_reader_test SOURCES json_reader_test.cc LINK markerless_io nlohmann_json::nlohmann_json)
markerless_add_test(io tracking_result_test SOURCES tracking_result_test.cc LINK markerless_io)
markerless_add_test(io c3d_test SOURCES c3d_test.cc LINK markerless_io)
markerless_add_test(io result_exports_test SOURCES result_exports_test.cc LINK markerless_io assimp::assimp)
