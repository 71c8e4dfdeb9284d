// Files for other tools, made from a tracking result (io/tracking_result.h): the animated body as
// glTF 2.0, and the 15 evaluation joints (body/joint_map.h) as TRC (OpenSim, Pose2Sim) and C3D.
//
// Axes. The tracker works in the capture's calibration world, whose up direction is the
// manifest's world_up (+Y for CMU-style synthetic captures, +Z for Qualisys and most labs). Each
// format gets the axes its users expect, by the smallest rotation R that takes world_up to the
// format's up axis (so the horizontal axes move as little as possible):
//   glTF  +Y up (glTF 2.0's convention; Blender and three.js read it so): a root node "world"
//         holds R_y; below it the skeleton is in world coordinates, as in body.glb.
//   TRC   +Y up too (OpenSim's convention). A Y-up world is unchanged; a Z-up world (x, y, z)
//         becomes (y, z, x), the axes Pose2Sim writes its TRC in for the same calibration, so the
//         two tools' files of one capture agree; another up direction: R_y * world.
//   C3D   +Z up (the laboratory convention of Vicon, Qualisys, Mokka): points = R_z * world,
//         with POINT:X_SCREEN = +X and Y_SCREEN = +Z. A Z-up world is unchanged; a Y-up world
//         (x, y, z) becomes (x, -z, y).
// Units: glTF metres; TRC and C3D millimetres. Time: tracked frame k is at k / rate seconds from
// the first tracked frame; TRC Frame# and the C3D first frame number are 1-based capture frame
// numbers (capture frame f is number f + 1), so a result that starts at frame 30 says 31.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "markerless/io/body_file.h"
#include "markerless/io/tracking_result.h"
#include "markerless/io/trc.h"

namespace markerless {

enum class ExportFormat { kGltf, kTrc, kC3d };

// "gltf" (written as .glb, or .gltf when the path says so), "trc", "c3d".
std::string_view ExportFormatName(ExportFormat format);
// nullopt for other names.
std::optional<ExportFormat> ParseExportFormat(std::string_view name);
// The file name a result folder uses for each format: motion.glb, joints.trc, joints.c3d.
std::string DefaultExportFileName(ExportFormat format);

// The smallest rotation taking world_up (any non-zero vector) to target_up (a unit axis).
Eigen::Matrix3d RotationTakingUpTo(const Eigen::Vector3d& world_up,
                                   const Eigen::Vector3d& target_up);

// The glTF export's animation of a result: its states as skeleton frames at the result's rate,
// with the "world" node turning world_up onto +Y (above).
BodyAnimation ResultAnimation(const TrackingResult& result, const Eigen::Vector3d& world_up);

// TRC axes from world axes (above).
Eigen::Matrix3d TrcFromWorld(const Eigen::Vector3d& world_up);

// Joints (a result's 15) as trajectories in `file_from_world` axes, metres.
MarkerTrajectories ResultJointTrajectories(const GroundTruthJoints& joints,
                                           const Eigen::Matrix3d& file_from_world);

// Reads a joints file of any tool into the world axes of a capture whose up is `world_up`, by
// the extension: .trc (the TRC axes above: TrcFromWorld inverted, which is also how Pose2Sim's
// TRC of a Z-up calibration maps back), .c3d (the C3D axes above inverted), .json / .csv
// (ground-truth joints, already in world axes). Metres; NaN = missing. The readers' IoError /
// ParseError; InvalidInputError for another extension.
MarkerTrajectories ReadJointsFileInWorld(const std::filesystem::path& path,
                                         const Eigen::Vector3d& world_up);

// Writes one export of `result` to `path` (atomically) with the axes above for `world_up`; the
// TRC and C3D points are `joints` (the result's 15 joints; the overload without it takes
// result.joints).
// InvalidInputError for a result without frames (nothing to animate), a zero or non-finite
// world_up, or a glTF path that does not end in .glb / .gltf.
void WriteResultExport(const std::filesystem::path& path, ExportFormat format,
                       const TrackingResult& result, const Eigen::Vector3d& world_up);
void WriteResultExport(const std::filesystem::path& path, ExportFormat format,
                       const TrackingResult& result, const GroundTruthJoints& joints,
                       const Eigen::Vector3d& world_up);

}  // namespace markerless
