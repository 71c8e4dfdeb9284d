// A pinhole camera with OpenCV's distortion model (k1 k2 p1 p2 k3).
//
// Conventions (used everywhere in Markerless):
//  - Units: metres for points, pixels for image coordinates, radians for angles.
//  - x_in_cam = cam_from_world * x_in_world. The camera looks along +Z; x points right and y
//    down in the image (OpenCV's camera frame).
//  - Pixel coordinates (u, v): u to the right, v down, and (0, 0) is the CENTRE of the top-left
//    pixel, so the image spans [-0.5, width - 0.5] x [-0.5, height - 0.5]. Pixel (x, y) of an
//    image covers [x - 0.5, x + 0.5] x [y - 0.5, y + 0.5].
//  - K = [fx 0 cx; 0 fy cy; 0 0 1] maps normalised coordinates to pixels (no skew).
//
// Projection (OpenCV's model, cv::projectPoints):
//   (x, y) = (X / Z, Y / Z)                                       normalised coordinates
//   r2 = x^2 + y^2,  radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//   x_d = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   y_d = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//   (u, v) = (fx x_d + cx, fy y_d + cy)
// Beyond the radius where r (1 + k1 r^2 + k2 r^4 + k3 r^6) stops increasing, the polynomial folds
// back and such projections are meaningless (render/mesh_painter clips geometry to that disc).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <string>

namespace markerless {

struct Camera {
  // Points closer to the camera plane than this (or behind it) do not project [m].
  static constexpr double kMinDepth = 1e-6;

  std::string name;  // e.g. "cam1"; named in error messages
  int width = 0;     // image size [pixels]
  int height = 0;
  double fx = 0.0;  // focal lengths [pixels]
  double fy = 0.0;
  double cx = 0.0;  // principal point [pixels, pixel-centre convention]
  double cy = 0.0;
  std::array<double, 5> distortion{};  // k1 k2 p1 p2 k3 (OpenCV order); all zero = pinhole
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();  // metres

  // Pixel of a world point; std::nullopt when its camera depth z <= min_depth (behind the
  // camera). Points outside the image still project (check InImage).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& x_in_world,
                                         double min_depth = kMinDepth) const;
  // Pixel of a point in the camera frame; requires x_in_cam.z() > 0.
  Eigen::Vector2d ProjectCamPoint(const Eigen::Vector3d& x_in_cam) const;

  bool HasDistortion() const;
  // Normalised undistorted (x, y) -> normalised distorted (x_d, y_d), the formula above.
  Eigen::Vector2d DistortNormalized(const Eigen::Vector2d& undistorted) const;
  // Inverse of DistortNormalized by Newton's method (converges in a few steps for real lenses,
  // inside the region where the distortion is monotonic).
  Eigen::Vector2d UndistortNormalized(const Eigen::Vector2d& distorted) const;

  // Normalised undistorted coordinates of a pixel: the ray direction (x, y, 1) in the camera frame.
  Eigen::Vector2d PixelToNormalized(const Eigen::Vector2d& pixel) const;
  // The world point on the pixel's ray at camera depth z = depth [m].
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel, double depth) const;

  // Camera centre in world coordinates [m].
  Eigen::Vector3d CentreInWorld() const;
  // Unit viewing direction (the camera's +Z axis) in world coordinates.
  Eigen::Vector3d ViewDirectionInWorld() const;

  // True when the pixel lies on the image: -0.5 <= u < width - 0.5, same for v.
  bool InImage(const Eigen::Vector2d& pixel) const;

  // The same camera at another resolution (e.g. factor 0.5 for half size): width and height
  // become round(factor * size), and with s = new_size / size (per axis, == factor when the
  // product is whole) fx' = s fx and cx' = (cx + 0.5) s - 0.5, which keeps the pixel-centre
  // convention: a point at pixel u lands at (u + 0.5) s - 0.5. Distortion is unchanged.
  Camera Scaled(double factor) const;

  // Throws InvalidInputError naming the camera and the bad value: size < 1, focal lengths not
  // finite and > 0, principal point or distortion not finite, pose not a finite rigid motion.
  void Validate() const;
};

// A distortion-free camera at `eye` looking at `target`, with `up` (world) pointing up in the
// image; fx = fy = (width / 2) / tan(horizontal_fov / 2), principal point at the image centre
// ((width - 1) / 2, (height - 1) / 2). Throws InvalidInputError for a fov outside (0, pi),
// eye == target or up parallel to the viewing direction.
Camera MakeLookAtCamera(std::string name, int width, int height, double horizontal_fov_rad,
                        const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                        const Eigen::Vector3d& up);

}  // namespace markerless
