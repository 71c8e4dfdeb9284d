#include "markerless/geometry/rotation.h"

#include <cctype>
#include <cmath>
#include <numbers>

namespace markerless {

Eigen::Matrix3d AxisRotation(Axis axis, double angle) {
  static const Eigen::Vector3d kUnit[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                           Eigen::Vector3d::UnitZ()};
  return Eigen::AngleAxisd(angle, kUnit[static_cast<int>(axis)]).toRotationMatrix();
}

std::optional<EulerOrder> EulerOrder::FromString(const std::string& letters) {
  if (letters.size() != 3) return std::nullopt;
  EulerOrder order;
  bool seen[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(letters[i])));
    if (c < 'X' || c > 'Z') return std::nullopt;
    const int index = c - 'X';
    if (seen[index]) return std::nullopt;
    seen[index] = true;
    order.axes[i] = static_cast<Axis>(index);
  }
  return order;
}

std::string EulerOrder::ToString() const {
  std::string letters;
  for (Axis axis : axes) letters += static_cast<char>('X' + static_cast<int>(axis));
  return letters;
}

Eigen::Matrix3d RotationFromEuler(const Eigen::Vector3d& angles, EulerOrder order) {
  return AxisRotation(order.axes[0], angles[0]) * AxisRotation(order.axes[1], angles[1]) *
         AxisRotation(order.axes[2], angles[2]);
}

Eigen::Vector3d EulerFromRotation(const Eigen::Matrix3d& r, EulerOrder order) {
  // For R = Ri(a) Rj(b) Rk(c) with (i, j, k) a permutation of (0, 1, 2) and s = +1 for an even
  // permutation (XYZ, YZX, ZXY), -1 for an odd one:
  //   R(i,k) = s sin b,  R(j,k) = -s sin a cos b,  R(k,k) = cos a cos b,
  //   R(i,j) = -s cos b sin c,  R(i,i) = cos b cos c.
  const int i = static_cast<int>(order.axes[0]);
  const int j = static_cast<int>(order.axes[1]);
  const int k = static_cast<int>(order.axes[2]);
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double sin_b = std::clamp(s * r(i, k), -1.0, 1.0);
  const double cos_b = std::hypot(r(i, i), r(i, j));
  double a, b, c;
  if (cos_b > 1e-9) {
    b = std::atan2(sin_b, cos_b);
    a = std::atan2(-s * r(j, k), r(k, k));
    c = std::atan2(-s * r(i, j), r(i, i));
  } else {
    // Gimbal lock: only a combination of a and c is defined; take c = 0, then R = Ri(a) Rj(b)
    // and R(k,j) = s sin a, R(j,j) = cos a.
    b = sin_b > 0 ? std::numbers::pi / 2 : -std::numbers::pi / 2;
    a = std::atan2(s * r(k, j), r(j, j));
    c = 0.0;
  }
  return {a, b, c};
}

double WrapAngle(double angle) {
  const double two_pi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle + std::numbers::pi, two_pi);
  if (wrapped <= 0) wrapped += two_pi;
  return wrapped - std::numbers::pi;
}

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return LogRotation(a.transpose() * b).norm();
}

Eigen::Vector3d LogRotation(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd angle_axis(Eigen::Quaterniond(rotation).normalized());
  double angle = angle_axis.angle();
  Eigen::Vector3d axis = angle_axis.axis();
  if (angle > std::numbers::pi) {
    angle = 2.0 * std::numbers::pi - angle;
    axis = -axis;
  }
  return axis * angle;
}

Eigen::Matrix3d ExpRotation(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

Eigen::Matrix3d RotationBetweenDirections(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
}

}  // namespace markerless
