#include "markerless/camera/camera.h"

#include <cmath>
#include <numbers>

#include "markerless/util/error.h"

namespace markerless {

namespace {

// The distortion and its 2x2 Jacobian d(x_d, y_d) / d(x, y) at a normalised point.
Eigen::Vector2d Distort(const std::array<double, 5>& d, const Eigen::Vector2d& p,
                        Eigen::Matrix2d* jacobian) {
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const Eigen::Vector2d out(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (jacobian) {
    const double dradial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);  // d radial / d r2
    (*jacobian)(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x;
    (*jacobian)(0, 1) = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
    (*jacobian)(1, 0) = (*jacobian)(0, 1);
    (*jacobian)(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return out;
}

}  // namespace

std::optional<Eigen::Vector2d> Camera::Project(const Eigen::Vector3d& x_in_world,
                                               double min_depth) const {
  const Eigen::Vector3d x_in_cam = cam_from_world * x_in_world;
  if (!(x_in_cam.z() > min_depth)) return std::nullopt;
  return ProjectCamPoint(x_in_cam);
}

Eigen::Vector2d Camera::ProjectCamPoint(const Eigen::Vector3d& x_in_cam) const {
  const Eigen::Vector2d normalized = x_in_cam.head<2>() / x_in_cam.z();
  const Eigen::Vector2d distorted = DistortNormalized(normalized);
  return {fx * distorted.x() + cx, fy * distorted.y() + cy};
}

bool Camera::HasDistortion() const {
  for (double d : distortion)
    if (d != 0.0) return true;
  return false;
}

Eigen::Vector2d Camera::DistortNormalized(const Eigen::Vector2d& undistorted) const {
  return Distort(distortion, undistorted, nullptr);
}

Eigen::Vector2d Camera::UndistortNormalized(const Eigen::Vector2d& distorted) const {
  if (!HasDistortion()) return distorted;
  // Newton's method on f(p) = Distort(p) - distorted, starting at the distorted point.
  Eigen::Vector2d p = distorted;
  for (int iteration = 0; iteration < 100; ++iteration) {
    Eigen::Matrix2d jacobian;
    const Eigen::Vector2d residual = Distort(distortion, p, &jacobian) - distorted;
    if (residual.norm() <= 1e-15 * (1.0 + distorted.norm())) break;
    const double det = jacobian.determinant();
    if (!(std::abs(det) > 1e-300)) break;
    const Eigen::Vector2d step = jacobian.inverse() * residual;
    p -= step;
    if (step.norm() <= 1e-16 * (1.0 + p.norm())) break;
  }
  return p;
}

Eigen::Vector2d Camera::PixelToNormalized(const Eigen::Vector2d& pixel) const {
  return UndistortNormalized({(pixel.x() - cx) / fx, (pixel.y() - cy) / fy});
}

Eigen::Vector3d Camera::Unproject(const Eigen::Vector2d& pixel, double depth) const {
  const Eigen::Vector2d normalized = PixelToNormalized(pixel);
  const Eigen::Vector3d x_in_cam(normalized.x() * depth, normalized.y() * depth, depth);
  return cam_from_world.inverse(Eigen::Isometry) * x_in_cam;
}

Eigen::Vector3d Camera::CentreInWorld() const {
  // 0 = R c + t  =>  c = -R^T t.
  return -(cam_from_world.linear().transpose() * cam_from_world.translation());
}

Eigen::Vector3d Camera::ViewDirectionInWorld() const {
  return cam_from_world.linear().row(2).transpose();
}

bool Camera::InImage(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() < height - 0.5;
}

Camera Camera::Scaled(double factor) const {
  if (!(std::isfinite(factor) && factor > 0.0)) {
    MARKERLESS_THROW(InvalidInputError, "camera '{}': scale factor {} must be finite and > 0", name,
                     factor);
  }
  Camera scaled = *this;
  scaled.width = static_cast<int>(std::lround(width * factor));
  scaled.height = static_cast<int>(std::lround(height * factor));
  if (scaled.width < 1 || scaled.height < 1) {
    MARKERLESS_THROW(InvalidInputError, "camera '{}': scaling {}x{} by {} leaves no pixels", name,
                     width, height, factor);
  }
  const double sx = static_cast<double>(scaled.width) / width;
  const double sy = static_cast<double>(scaled.height) / height;
  scaled.fx = fx * sx;
  scaled.fy = fy * sy;
  scaled.cx = (cx + 0.5) * sx - 0.5;
  scaled.cy = (cy + 0.5) * sy - 0.5;
  return scaled;
}

void Camera::Validate() const {
  auto fail = [&](const std::string& what) {
    MARKERLESS_THROW(InvalidInputError, "camera '{}': {}", name, what);
  };
  if (width < 1 || height < 1)
    fail(fmt::format("image size {}x{} must be at least 1x1", width, height));
  if (!(std::isfinite(fx) && fx > 0.0)) fail(fmt::format("fx = {} must be finite and > 0", fx));
  if (!(std::isfinite(fy) && fy > 0.0)) fail(fmt::format("fy = {} must be finite and > 0", fy));
  if (!std::isfinite(cx)) fail(fmt::format("cx = {} must be finite", cx));
  if (!std::isfinite(cy)) fail(fmt::format("cy = {} must be finite", cy));
  static constexpr const char* kDistortionNames[5] = {"k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 5; ++i) {
    if (!std::isfinite(distortion[i]))
      fail(fmt::format("distortion {} = {} must be finite", kDistortionNames[i], distortion[i]));
  }
  if (!cam_from_world.matrix().allFinite()) fail("cam_from_world is not finite");
  const Eigen::Matrix3d rotation = cam_from_world.linear();
  const double orthogonality =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-6 || rotation.determinant() < 0.0) {
    fail(fmt::format(
        "cam_from_world rotation is not a rotation (|R^T R - I| = {:.3g}, det = {:.6g})",
        orthogonality, rotation.determinant()));
  }
}

Camera MakeLookAtCamera(std::string name, int width, int height, double horizontal_fov_rad,
                        const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                        const Eigen::Vector3d& up) {
  if (!(horizontal_fov_rad > 0.0 && horizontal_fov_rad < std::numbers::pi)) {
    MARKERLESS_THROW(InvalidInputError, "camera '{}': horizontal fov {} rad must be in (0, pi)",
                     name, horizontal_fov_rad);
  }
  const Eigen::Vector3d forward = target - eye;
  if (!(forward.norm() > 0.0) || !forward.allFinite()) {
    MARKERLESS_THROW(InvalidInputError, "camera '{}': eye and target must differ", name);
  }
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d right = z.cross(up);  // image x; y = z x x then points down
  if (!(right.norm() > 1e-9 * up.norm()) || !(up.norm() > 0.0)) {
    MARKERLESS_THROW(InvalidInputError, "camera '{}': up ({}, {}, {}) is parallel to the view",
                     name, up.x(), up.y(), up.z());
  }
  const Eigen::Vector3d x = right.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam_rotation;
  world_from_cam_rotation << x, y, z;
  Camera camera;
  camera.name = std::move(name);
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = 0.5 * width / std::tan(0.5 * horizontal_fov_rad);
  camera.cx = 0.5 * (width - 1);
  camera.cy = 0.5 * (height - 1);
  camera.cam_from_world.linear() = world_from_cam_rotation.transpose();
  camera.cam_from_world.translation() = -(world_from_cam_rotation.transpose() * eye);
  camera.Validate();
  return camera;
}

}  // namespace markerless
