#include "markerless/body/builtin_motion.h"

#include <cmath>
#include <numbers>

#include "markerless/body/kinematics.h"
#include "markerless/geometry/angles.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

// Writes a desired joint rotation, about axes of the world at the rest pose (X left, Y up, Z
// forward for a skeleton facing +Z), into the joint's rotation channels: in the joint's own frame,
// whose rest orientation in the world is W (an ASF bone's `axis`; identity for the sample
// humanoid), the rotation is W^T rotation W; decomposed in the joint's rotation order. So the
// walk is the same on skeletons whose joint frames differ. The joint must have the channels.
void SetJointRotation(const Skeleton& skeleton, int joint, const Eigen::Matrix3d& rotation,
                      const JointTransforms& rest, Eigen::VectorXd* frame) {
  const Joint& j = skeleton.joint(joint);
  const Eigen::Matrix3d w = rest[joint].linear();
  const Eigen::Vector3d angles = EulerFromRotation(w.transpose() * rotation * w, j.rotation_order);
  for (int k = 0; k < 3; ++k) {
    const DofType type = static_cast<DofType>(static_cast<int>(DofType::kRx) +
                                              static_cast<int>(j.rotation_order.axes[k]));
    const std::optional<int> channel = skeleton.FindChannel(joint, type);
    if (!channel && std::abs(angles[k]) >= 1e-12)
      MARKERLESS_THROW(InvalidInputError,
                       "the built-in walk cannot drive this skeleton: joint '{}' has no {} channel",
                       j.name, DofTypeName(type));
    if (channel) (*frame)[*channel] = angles[k];
  }
}

void SetChannel(const Skeleton& skeleton, int joint, DofType type, double value,
                Eigen::VectorXd* frame) {
  const std::optional<int> channel = skeleton.FindChannel(joint, type);
  if (!channel)
    MARKERLESS_THROW(InvalidInputError,
                     "the built-in walk cannot drive this skeleton: joint '{}' has no {} channel",
                     skeleton.joint(joint).name, DofTypeName(type));
  (*frame)[*channel] = value;
}

// The elbow's hinge channel and the sign of a flexion on it: the sample humanoid's Ry (flexion
// -Ry on the left, +Ry on the right), else the joint's only rotation channel (a CMU ASF radius:
// rx), signed so that flexing from the rest pose moves the hand forward (+Z, the way the walk
// faces at heading 0).
struct ElbowHinge {
  int channel = -1;
  double sign = 1.0;
};

ElbowHinge FindElbowHinge(const Skeleton& skeleton, int radius, int side) {
  const Joint& joint = skeleton.joint(radius);
  if (const std::optional<int> ry = skeleton.FindChannel(radius, DofType::kRy);
      ry && joint.channels.size() == 3)
    return {*ry, side == 0 ? -1.0 : 1.0};
  std::vector<int> rotations;
  for (int c = 0; c < static_cast<int>(joint.channels.size()); ++c)
    if (IsRotation(joint.channels[c])) rotations.push_back(skeleton.ChannelOffset(radius) + c);
  if (rotations.size() != 1)
    MARKERLESS_THROW(InvalidInputError,
                     "the built-in walk cannot drive this skeleton: its elbow '{}' has neither "
                     "three rotation channels nor a single hinge channel",
                     joint.name);
  const auto hand_z = [&](double angle) {
    Eigen::VectorXd frame = skeleton.RestFrame();
    frame[rotations[0]] += angle;
    JointTransforms transforms;
    ComputeJointTransforms(skeleton, frame, &transforms);
    const std::vector<int> children = skeleton.Children(radius);
    return children.empty() ? EndSitePosition(skeleton, transforms, radius).z()
                            : transforms[children[0]].translation().z();
  };
  return {rotations[0], hand_z(0.3) >= hand_z(-0.3) ? 1.0 : -1.0};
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
  const ElbowHinge elbow_hinge[2] = {FindElbowHinge(skeleton, radius[0], 0),
                                     FindElbowHinge(skeleton, radius[1], 1)};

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
    SetJointRotation(skeleton, root, AxisRotation(Axis::kY, heading + pelvis_twist),
                     rest_transforms, &frame);
    SetJointRotation(skeleton, thorax, AxisRotation(Axis::kY, -1.6 * pelvis_twist), rest_transforms,
                     &frame);

    for (int side = 0; side < 2; ++side) {
      const double leg_phase = phase + side * std::numbers::pi;
      // Hip flexion (leg forward, +Z) is a negative rotation about X; flexion leads the cycle.
      const double hip = options.hip_swing_deg * kDegree * std::sin(leg_phase);
      SetJointRotation(skeleton, femur[side], AxisRotation(Axis::kX, -hip - 4.0 * kDegree),
                       rest_transforms, &frame);
      // The knee flexes (positive about X) during swing, when the hip moves forward.
      const double swing = std::max(0.0, std::cos(leg_phase));
      const double knee = (6.0 + options.knee_swing_deg * swing * swing) * kDegree;
      SetChannel(skeleton, tibia[side], DofType::kRx, knee, &frame);
      // Arms hang ~80 degrees below the T-pose and swing opposite to the leg of their side.
      const double arm_down = (side == 0 ? -1.0 : 1.0) * 80.0 * kDegree;
      const double arm_swing = -options.arm_swing_deg * kDegree * std::sin(leg_phase);
      SetJointRotation(skeleton, humerus[side],
                       AxisRotation(Axis::kX, arm_swing) * AxisRotation(Axis::kZ, arm_down),
                       rest_transforms, &frame);
      const double elbow = (18.0 + 10.0 * std::max(0.0, -std::sin(leg_phase))) * kDegree;
      frame[elbow_hinge[side].channel] = elbow_hinge[side].sign * elbow;
    }
    motion.frames.row(f) = frame.transpose();
  }
  return motion;
}

}  // namespace markerless
