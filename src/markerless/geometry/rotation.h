// Rotations with explicit Euler orders, and rigid transforms.
//
// Conventions (used everywhere in Markerless):
//  - Rotation matrices act on column vectors: x_in_parent = parent_from_child * x_in_child.
//  - Angles are radians, right-handed (counter-clockwise looking down the axis).
//  - An EulerOrder names the matrix product from left to right: order ZYX with angles (a, b, c)
//    means R = Rz(a) * Ry(b) * Rx(c), i.e. the vector is rotated about X first, then Y, then Z.
//    This is BVH's reading of "CHANNELS 3 Zrotation Yrotation Xrotation"; an ASF/AMC "dof rx ry rz"
//    (rotate about x first) is order ZYX too.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <string>

namespace markerless {

enum class Axis { kX = 0, kY = 1, kZ = 2 };

// Rotation by `angle` radians about a coordinate axis.
Eigen::Matrix3d AxisRotation(Axis axis, double angle);

// A Tait-Bryan order: three distinct axes, leftmost factor first.
struct EulerOrder {
  std::array<Axis, 3> axes = {Axis::kZ, Axis::kY, Axis::kX};

  static EulerOrder ZYX() { return {{Axis::kZ, Axis::kY, Axis::kX}}; }
  static EulerOrder XYZ() { return {{Axis::kX, Axis::kY, Axis::kZ}}; }
  // Parses "XYZ", "zyx", ...; std::nullopt unless three distinct axis letters.
  static std::optional<EulerOrder> FromString(const std::string& letters);
  std::string ToString() const;  // e.g. "ZYX"
  bool operator==(const EulerOrder&) const = default;
};

// R = R_axes[0](angles[0]) * R_axes[1](angles[1]) * R_axes[2](angles[2]).
Eigen::Matrix3d RotationFromEuler(const Eigen::Vector3d& angles, EulerOrder order);

// Inverse of RotationFromEuler: the middle angle lies in [-pi/2, pi/2], the others in (-pi, pi].
// At gimbal lock (middle angle +-pi/2) the last angle is set to 0.
Eigen::Vector3d EulerFromRotation(const Eigen::Matrix3d& rotation, EulerOrder order);

// Wraps an angle to (-pi, pi].
double WrapAngle(double angle);

// Angle in radians of the relative rotation a^T b (0 when equal), robust near 0 and pi.
double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// Rotation vector (axis * angle) of a rotation matrix, and back.
Eigen::Vector3d LogRotation(const Eigen::Matrix3d& rotation);
Eigen::Matrix3d ExpRotation(const Eigen::Vector3d& rotation_vector);

// The rotation taking unit direction `from` onto unit direction `to` by the shortest arc.
Eigen::Matrix3d RotationBetweenDirections(const Eigen::Vector3d& from, const Eigen::Vector3d& to);

}  // namespace markerless
