// A multi-view rig (named cameras) and preset rig generators.
//
// Conventions: those of camera/camera.h (metres, radians, pixel centres). The preset generators
// work in any world frame given by an explicit unit `world_up`; their defaults are Y-up with the
// floor at y = 0 (the built-in humanoid's frame).
#pragma once

#include <Eigen/Core>

#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "markerless/camera/camera.h"

namespace markerless {

struct Rig {
  std::vector<Camera> cameras;  // order = camera index everywhere

  int NumCameras() const { return static_cast<int>(cameras.size()); }
  // The camera called `name`; nullptr when absent.
  const Camera* Find(std::string_view name) const;
  // The camera called `name`; InvalidInputError listing the rig's names when absent.
  const Camera& Get(std::string_view name) const;
  // Index of the camera called `name`; -1 when absent.
  int IndexOf(std::string_view name) const;
  std::vector<std::string> Names() const;
  // Every camera Camera::Scaled(factor) (same names and poses).
  Rig Scaled(double factor) const;
  // InvalidInputError unless: at least one camera, names non-empty and unique, and every camera
  // passes Camera::Validate (the message names the camera).
  void Validate() const;
};

// K cameras evenly spaced on a horizontal ring around `target`, all looking at it.
// Camera k sits at azimuth a_k = start_angle_rad + 2 pi k / num_cameras, at horizontal distance
// radius_m from the target and height heights_m[k % size] (measured along world_up from the
// world origin's floor plane, world_up . x = 0):
//   eye_k = h_k up + (target - (target . up) up) + radius (cos a_k e1 + sin a_k e2),
// with e1 = world +Z projected onto the floor plane (world +X when up is within ~25 deg of +-Z),
// normalised, and e2 = up x e1, so azimuth grows counter-clockwise seen from above. For the
// Y-up default, camera 0 (start 0) is at +Z, in front of the humanoid (which faces +Z), and
// camera 1 of a 4-ring is at +X. Cameras are pinhole (no distortion), principal point at
// the image centre, `world_up` up in the image (MakeLookAtCamera).
struct RingRigOptions {
  int num_cameras = 4;                    // K >= 1
  double radius_m = 4.0;                  // horizontal distance from the target [m], > 0
  std::vector<double> heights_m = {1.6};  // camera heights [m]; camera k uses heights_m[k % size]
  Eigen::Vector3d target = {0, 0.9, 0};   // all cameras look here (centre of the volume) [m]
  Eigen::Vector3d world_up = {0, 1, 0};   // unit (normalised internally; must be non-zero)
  double start_angle_rad = 0;             // camera 0 azimuth; then evenly spaced
  int width = 640;                        // image size [pixels]
  int height = 480;
  double horizontal_fov_rad = 60.0 * std::numbers::pi / 180.0;  // in (0, pi)
  std::string name_prefix = "cam";                              // names cam1, cam2, ... (1-based)
};
// InvalidInputError naming the bad option (count < 1, radius <= 0, no heights, non-finite
// values, zero up, bad size or fov).
Rig MakeRingRig(const RingRigOptions& options);

// Preset spec: "ring:K" or "ring:K:key=value,key=value,..." with keys
//   radius         radius_m [m]
//   height         one height or several separated by '/' (cycled over the cameras) [m]
//   fov            horizontal field of view [degrees]
//   target_height  height of the target (on the vertical axis through the origin) [m]
//   start          azimuth of camera 0 [degrees]
// e.g. "ring:8:radius=3.5,height=0.8/2.4". Unlisted keys keep the RingRigOptions defaults.
// Y-up world. Throws InvalidInputError naming the spec and the bad part.
Rig MakePresetRig(std::string_view spec, int width, int height);
// True when `spec` starts with "ring:" (so it names a preset, not a calibration file).
bool IsPresetRigSpec(std::string_view spec);

// The point nearest (least squares) to every camera's optical axis: where a rig looks, e.g. the
// centre of its capture volume [m, world]. InvalidInputError for fewer than 2 cameras or
// (nearly) parallel axes.
Eigen::Vector3d RigGazePoint(const Rig& rig);

}  // namespace markerless
