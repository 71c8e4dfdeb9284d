#include "markerless/body/builtin_motion.h"

#include <cmath>
#include <numbers>

#include "markerless/body/kinematics.h"
#include "markerless/geometry/angles.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

// Writes a desired joint rotation (relative to the joint's rest frame) into the joint's rotation
// channels by decomposing it in the joint's rotation order; the joint must have all three.
void SetJointRotation(const Skeleton& skeleton, int joint, const Eigen::Matrix3d& rotation,
                      Eigen::VectorXd* frame) {
  const Joint& j = skeleton.joint(joint);
  const Eigen::Vector3d angles = EulerFromRotation(rotation, j.rotation_order);
  for (int k = 0; k < 3; ++k) {
    const DofType type = static_cast<DofType>(static_cast<int>(DofType::kRx) +
                                              static_cast<int>(j.rotation_order.axes[k]));
    const std::optional<int> channel = skeleton.FindChannel(joint, type);
    MARKERLESS_CHECK(channel.has_value() || std::abs(angles[k]) < 1e-12,
                     "joint '{}' lacks channel {} needed by the walk", j.name, DofTypeName(type));
    if (channel) (*frame)[*channel] = angles[k];
  }
}

void SetChannel(const Skeleton& skeleton, int joint, DofType type, double value,
                Eigen::VectorXd* frame) {
  const std::optional<int> channel = skeleton.FindChannel(joint, type);
  MARKERLESS_CHECK(channel.has_value(), "joint '{}' has no channel {} needed by the walk",
                   skeleton.joint(joint).name, DofTypeName(type));
  (*frame)[*channel] = value;
}

}  // namespace

bool WalkMotionOptions::Check() const {
  return std::isfinite(duration_s) && duration_s > 0 && std::isfinite(frame_rate_hz) &&
         frame_rate_hz > 0 && std::isfinite(cycle_s) && cycle_s > 0 && std::isfinite(speed_mps) &&
         speed_mps >= 0 && std::isfinite(path_radius_m) && path_radius_m >= 0 &&
         std::isfinite(hip_swing_deg) && std::isfinite(knee_swing_deg) &&
         std::isfinite(arm_swing_deg) && std::isfinite(start_phase);
}

Motion MakeWalkMotion(const Skeleton& skeleton, const WalkMotionOptions& options) {
  MARKERLESS_CHECK(options.Check(), "invalid walk motion options");
  const int root = skeleton.JointIndex("root");
  const int femur[2] = {skeleton.JointIndex("lfemur"), skeleton.JointIndex("rfemur")};
  const int tibia[2] = {skeleton.JointIndex("ltibia"), skeleton.JointIndex("rtibia")};
  const int humerus[2] = {skeleton.JointIndex("lhumerus"), skeleton.JointIndex("rhumerus")};
  const int radius[2] = {skeleton.JointIndex("lradius"), skeleton.JointIndex("rradius")};
  const int thorax = skeleton.JointIndex("thorax");

  // Standing height of the pelvis: the rest-pose distance from the root down to the lowest toe.
  const std::vector<Eigen::Vector3d> rest = ComputeJointPositions(skeleton, skeleton.RestFrame());
  JointTransforms rest_transforms;
  ComputeJointTransforms(skeleton, skeleton.RestFrame(), &rest_transforms);
  double lowest = 0.0;
  for (int j = 0; j < skeleton.NumJoints(); ++j)
    lowest = std::min(lowest, EndSitePosition(skeleton, rest_transforms, j).y() - rest[root].y());
  const double pelvis_height = -lowest;

  const int num_frames = std::max(1, static_cast<int>(std::lround(options.duration_s *
                                                                  options.frame_rate_hz)));
  Motion motion;
  motion.frame_time = 1.0 / options.frame_rate_hz;
  motion.frames.setZero(num_frames, skeleton.NumChannels());
  for (int f = 0; f < num_frames; ++f) {
    const double t = f * motion.frame_time;
    const double phase = 2.0 * std::numbers::pi * (t / options.cycle_s + options.start_phase);
    Eigen::VectorXd frame = skeleton.RestFrame();

    // Path and heading (rotation about +Y; heading 0 walks along +Z).
    const double distance = options.speed_mps * t;
    Eigen::Vector3d position(0.0, 0.0, distance);
    double heading = 0.0;
    if (options.path_radius_m > 0) {
      // position = R (cos a, 0, -sin a) with a = distance / R; the body faces along the tangent
      // (-sin a, 0, -cos a), so it keeps turning left (its left side, +X, points at the centre).
      const double angle = distance / options.path_radius_m;
      position = options.path_radius_m * Eigen::Vector3d(std::cos(angle), 0.0, -std::sin(angle));
      heading = std::atan2(-std::sin(angle), -std::cos(angle));
    }
    // The pelvis bobs twice per cycle, lowest at heel strike, and slightly crouched overall.
    position.y() = pelvis_height - 0.025 + 0.015 * std::cos(2.0 * phase);
    SetChannel(skeleton, root, DofType::kTx, position.x(), &frame);
    SetChannel(skeleton, root, DofType::kTy, position.y(), &frame);
    SetChannel(skeleton, root, DofType::kTz, position.z(), &frame);
    const double pelvis_twist = 4.0 * kDegree * std::sin(phase);
    SetJointRotation(skeleton, root, AxisRotation(Axis::kY, heading + pelvis_twist), &frame);
    SetJointRotation(skeleton, thorax, AxisRotation(Axis::kY, -1.6 * pelvis_twist), &frame);

    for (int side = 0; side < 2; ++side) {
      const double leg_phase = phase + side * std::numbers::pi;
      // Hip flexion (leg forward, +Z) is a negative rotation about X; flexion leads the cycle.
      const double hip = options.hip_swing_deg * kDegree * std::sin(leg_phase);
      SetJointRotation(skeleton, femur[side], AxisRotation(Axis::kX, -hip - 4.0 * kDegree), &frame);
      // The knee flexes (positive about X) during swing, when the hip moves forward.
      const double swing = std::max(0.0, std::cos(leg_phase));
      const double knee = (6.0 + options.knee_swing_deg * swing * swing) * kDegree;
      SetChannel(skeleton, tibia[side], DofType::kRx, knee, &frame);
      // Arms hang ~80 degrees below the T-pose and swing opposite to the leg of their side.
      const double arm_down = (side == 0 ? -1.0 : 1.0) * 80.0 * kDegree;
      const double arm_swing = -options.arm_swing_deg * kDegree * std::sin(leg_phase);
      SetJointRotation(skeleton, humerus[side],
                       AxisRotation(Axis::kX, arm_swing) * AxisRotation(Axis::kZ, arm_down),
                       &frame);
      const double elbow = (18.0 + 10.0 * std::max(0.0, -std::sin(leg_phase))) * kDegree;
      SetChannel(skeleton, radius[side], DofType::kRy, side == 0 ? -elbow : elbow, &frame);
    }
    motion.frames.row(f) = frame.transpose();
  }
  return motion;
}

}  // namespace markerless
