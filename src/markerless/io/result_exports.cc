#include "markerless/io/result_exports.h"

#include <Eigen/Geometry>

#include <cmath>

#include "markerless/io/c3d.h"
#include "markerless/io/trc.h"
#include "markerless/util/file_util.h"
#include "markerless/util/error.h"
#include "markerless/util/require.h"

namespace markerless {

std::string_view ExportFormatName(ExportFormat format) {
  switch (format) {
    case ExportFormat::kGltf: return "gltf";
    case ExportFormat::kTrc: return "trc";
    case ExportFormat::kC3d: return "c3d";
  }
  return "?";
}

std::optional<ExportFormat> ParseExportFormat(std::string_view name) {
  for (ExportFormat format : {ExportFormat::kGltf, ExportFormat::kTrc, ExportFormat::kC3d})
    if (name == ExportFormatName(format)) return format;
  return std::nullopt;
}

std::string DefaultExportFileName(ExportFormat format) {
  switch (format) {
    case ExportFormat::kGltf: return "motion.glb";
    case ExportFormat::kTrc: return "joints.trc";
    case ExportFormat::kC3d: return "joints.c3d";
  }
  return "";
}

Eigen::Matrix3d RotationTakingUpTo(const Eigen::Vector3d& world_up,
                                   const Eigen::Vector3d& target_up) {
  MARKERLESS_REQUIRE(world_up.allFinite() && world_up.norm() > 0.0,
                     "world up direction ({}, {}, {}) must be a finite non-zero vector",
                     world_up.x(), world_up.y(), world_up.z());
  return Eigen::Quaterniond::FromTwoVectors(world_up.normalized(), target_up.normalized())
      .toRotationMatrix();
}

Eigen::Matrix3d TrcFromWorld(const Eigen::Vector3d& world_up) {
  const Eigen::Matrix3d smallest = RotationTakingUpTo(world_up, Eigen::Vector3d::UnitY());
  if ((world_up.normalized() - Eigen::Vector3d::UnitZ()).norm() > 1e-9) return smallest;
  Eigen::Matrix3d pose2sim;  // TRC (x, y, z) = world (y, z, x)
  pose2sim << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  return pose2sim;
}

BodyAnimation ResultAnimation(const TrackingResult& result, const Eigen::Vector3d& world_up) {
  BodyAnimation animation;
  animation.name = "tracked";
  animation.frame_rate_hz = result.info.frame_rate_hz;
  animation.file_from_world = RotationTakingUpTo(world_up, Eigen::Vector3d::UnitY());
  for (const Eigen::VectorXd& state : result.states)
    result.body.layout.FrameFromState(state, &animation.frames.emplace_back());
  return animation;
}

MarkerTrajectories ResultJointTrajectories(const GroundTruthJoints& joints,
                                           const Eigen::Matrix3d& file_from_world) {
  MarkerTrajectories trajectories;
  trajectories.frame_rate_hz = joints.frame_rate_hz;
  trajectories.units = "m";
  trajectories.marker_names = joints.joint_names;
  for (const auto& frame : joints.positions) {
    auto& out = trajectories.positions.emplace_back();
    for (const Eigen::Vector3d& p : frame) out.push_back(file_from_world * p);
  }
  return trajectories;
}

MarkerTrajectories ReadJointsFileInWorld(const std::filesystem::path& path,
                                         const Eigen::Vector3d& world_up) {
  const std::string extension = LowerExtension(path);
  MarkerTrajectories points;
  Eigen::Matrix3d file_from_world = Eigen::Matrix3d::Identity();
  if (extension == ".trc") {
    points = ReadTrc(path);
    file_from_world = TrcFromWorld(world_up);
  } else if (extension == ".c3d") {
    points = ReadC3d(path);
    file_from_world = RotationTakingUpTo(world_up, Eigen::Vector3d::UnitZ());
  } else if (extension == ".json" || extension == ".csv") {
    const GroundTruthJoints joints = ReadGroundTruthJoints(path);
    points.frame_rate_hz = joints.frame_rate_hz;
    points.units = "m";
    points.marker_names = joints.joint_names;
    points.positions = joints.positions;
    return points;
  } else {
    MARKERLESS_THROW(InvalidInputError,
                     "{}: a joints file is .trc, .c3d, .json or .csv, not '{}'", path.string(),
                     extension);
  }
  const Eigen::Matrix3d world_from_file = file_from_world.transpose();
  for (auto& frame : points.positions)
    for (Eigen::Vector3d& p : frame)
      if (p.allFinite()) p = world_from_file * p;
  return points;
}

void WriteResultExport(const std::filesystem::path& path, ExportFormat format,
                       const TrackingResult& result, const Eigen::Vector3d& world_up) {
  WriteResultExport(path, format, result, result.joints, world_up);
}

void WriteResultExport(const std::filesystem::path& path, ExportFormat format,
                       const TrackingResult& result, const GroundTruthJoints& joints,
                       const Eigen::Vector3d& world_up) {
  MARKERLESS_REQUIRE(!result.states.empty(), "{}: the result has no tracked frames to export",
                     path.string());
  const int first_frame_number = result.info.first_frame + 1;
  switch (format) {
    case ExportFormat::kGltf: {
      const std::string extension = LowerExtension(path);
      MARKERLESS_REQUIRE(extension == ".glb" || extension == ".gltf",
                         "{}: a glTF export ends in .glb or .gltf", path.string());
      SaveAnimatedBody(path, result.body, ResultAnimation(result, world_up));
      return;
    }
    case ExportFormat::kTrc: {
      TrcWriteOptions options;
      options.units = "mm";
      options.first_frame_number = first_frame_number;
      WriteTrc(path, ResultJointTrajectories(joints, TrcFromWorld(world_up)), options);
      return;
    }
    case ExportFormat::kC3d: {
      C3dWriteOptions options;
      options.units = "mm";
      options.first_frame_number = first_frame_number;
      options.description = "tracked joint (markerless)";
      WriteC3d(path,
               ResultJointTrajectories(joints, RotationTakingUpTo(world_up, Eigen::Vector3d::UnitZ())),
               options);
      return;
    }
  }
}

}  // namespace markerless
