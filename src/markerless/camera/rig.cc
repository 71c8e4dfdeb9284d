#include "markerless/camera/rig.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "markerless/util/error.h"

namespace markerless {

const Camera* Rig::Find(std::string_view name) const {
  for (const Camera& camera : cameras)
    if (camera.name == name) return &camera;
  return nullptr;
}

const Camera& Rig::Get(std::string_view name) const {
  const Camera* camera = Find(name);
  if (camera == nullptr) {
    MARKERLESS_THROW(InvalidInputError, "rig has no camera '{}' (cameras: {})", name,
                     fmt::join(Names(), ", "));
  }
  return *camera;
}

int Rig::IndexOf(std::string_view name) const {
  for (int i = 0; i < NumCameras(); ++i)
    if (cameras[i].name == name) return i;
  return -1;
}

std::vector<std::string> Rig::Names() const {
  std::vector<std::string> names;
  names.reserve(cameras.size());
  for (const Camera& camera : cameras) names.push_back(camera.name);
  return names;
}

Rig Rig::Scaled(double factor) const {
  Rig scaled;
  scaled.cameras.reserve(cameras.size());
  for (const Camera& camera : cameras) scaled.cameras.push_back(camera.Scaled(factor));
  return scaled;
}

void Rig::Validate() const {
  if (cameras.empty()) MARKERLESS_THROW(InvalidInputError, "rig has no cameras");
  std::set<std::string, std::less<>> seen;
  for (int i = 0; i < NumCameras(); ++i) {
    const Camera& camera = cameras[i];
    if (camera.name.empty())
      MARKERLESS_THROW(InvalidInputError, "rig camera {} has an empty name", i);
    if (!seen.insert(camera.name).second)
      MARKERLESS_THROW(InvalidInputError, "rig has two cameras named '{}'", camera.name);
    camera.Validate();
  }
}

Rig MakeRingRig(const RingRigOptions& options) {
  auto fail = [](const std::string& message) {
    MARKERLESS_THROW(InvalidInputError, "ring rig: {}", message);
  };
  if (options.num_cameras < 1)
    fail(fmt::format("num_cameras = {} must be at least 1", options.num_cameras));
  if (!(std::isfinite(options.radius_m) && options.radius_m > 0.0))
    fail(fmt::format("radius_m = {} must be finite and > 0", options.radius_m));
  if (options.heights_m.empty()) fail("heights_m is empty");
  for (double h : options.heights_m)
    if (!std::isfinite(h)) fail(fmt::format("height {} is not finite", h));
  if (!options.target.allFinite()) fail("target is not finite");
  if (!std::isfinite(options.start_angle_rad))
    fail(fmt::format("start_angle_rad = {} is not finite", options.start_angle_rad));
  if (!(options.world_up.allFinite() && options.world_up.norm() > 1e-12))
    fail("world_up must be finite and non-zero");
  if (options.width < 1 || options.height < 1)
    fail(fmt::format("image size {}x{} must be at least 1x1", options.width, options.height));
  if (!(options.horizontal_fov_rad > 0.0 && options.horizontal_fov_rad < std::numbers::pi))
    fail(fmt::format("horizontal_fov_rad = {} must be in (0, pi)", options.horizontal_fov_rad));

  const Eigen::Vector3d up = options.world_up.normalized();
  // e1: world +Z on the floor plane, or +X when up is close to +-Z (|up . Z| > cos 25 deg).
  const Eigen::Vector3d reference =
      std::abs(up.z()) > 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d e1 = (reference - reference.dot(up) * up).normalized();
  const Eigen::Vector3d e2 = up.cross(e1);
  const Eigen::Vector3d target_on_floor = options.target - options.target.dot(up) * up;

  Rig rig;
  rig.cameras.reserve(options.num_cameras);
  for (int k = 0; k < options.num_cameras; ++k) {
    const double azimuth =
        options.start_angle_rad + 2.0 * std::numbers::pi * k / options.num_cameras;
    const double height = options.heights_m[k % options.heights_m.size()];
    const Eigen::Vector3d eye =
        target_on_floor + height * up +
        options.radius_m * (std::cos(azimuth) * e1 + std::sin(azimuth) * e2);
    rig.cameras.push_back(MakeLookAtCamera(fmt::format("{}{}", options.name_prefix, k + 1),
                                           options.width, options.height,
                                           options.horizontal_fov_rad, eye, options.target, up));
  }
  return rig;
}

bool IsPresetRigSpec(std::string_view spec) { return spec.starts_with("ring:"); }

namespace {

// Strict finite number: the whole text must parse.
bool ParseDouble(std::string_view text, double* value) {
  if (text.empty()) return false;
  const std::string copy(text);
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(copy.c_str(), &end);
  return end == copy.c_str() + copy.size() && errno != ERANGE && std::isfinite(*value);
}

std::vector<std::string_view> Split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string_view::npos ? end : end - start));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return parts;
}

}  // namespace

Rig MakePresetRig(std::string_view spec, int width, int height) {
  auto fail = [&](std::string_view part, const std::string& message) {
    MARKERLESS_THROW(InvalidInputError,
                     "preset rig '{}': {} '{}' (expected ring:K or ring:K:key=value,... with "
                     "keys radius, height, fov, target_height, start)",
                     spec, message, part);
  };
  if (!IsPresetRigSpec(spec)) fail(spec, "unknown preset");
  std::string_view rest = spec.substr(5);
  const std::size_t colon = rest.find(':');
  const std::string_view count_text = rest.substr(0, colon);
  const std::string_view keys_text =
      colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);

  RingRigOptions options;
  options.width = width;
  options.height = height;
  double count = 0.0;
  if (!ParseDouble(count_text, &count) || count != std::floor(count) || count < 1 || count > 1000 ||
      count_text.find_first_not_of("0123456789") != std::string_view::npos) {
    fail(count_text, "camera count must be an integer in 1..1000, got");
  }
  options.num_cameras = static_cast<int>(count);

  if (colon != std::string_view::npos) {
    if (keys_text.empty()) fail(keys_text, "empty key list after ':', got");
    for (std::string_view item : Split(keys_text, ',')) {
      const std::size_t equals = item.find('=');
      if (equals == std::string_view::npos) fail(item, "expected key=value, got");
      const std::string_view key = item.substr(0, equals);
      const std::string_view value_text = item.substr(equals + 1);
      auto number = [&](std::string_view text) {
        double value = 0.0;
        if (!ParseDouble(text, &value)) fail(item, "not a finite number in");
        return value;
      };
      if (key == "radius") {
        options.radius_m = number(value_text);
        if (!(options.radius_m > 0.0)) fail(item, "radius must be > 0 in");
      } else if (key == "height") {
        options.heights_m.clear();
        for (std::string_view h : Split(value_text, '/')) options.heights_m.push_back(number(h));
      } else if (key == "fov") {
        const double degrees = number(value_text);
        if (!(degrees > 0.0 && degrees < 180.0)) fail(item, "fov must be in (0, 180) degrees in");
        options.horizontal_fov_rad = degrees * std::numbers::pi / 180.0;
      } else if (key == "target_height") {
        options.target = Eigen::Vector3d(0.0, number(value_text), 0.0);
      } else if (key == "start") {
        options.start_angle_rad = number(value_text) * std::numbers::pi / 180.0;
      } else {
        fail(item, "unknown key in");
      }
    }
  }
  if (width < 1 || height < 1)
    fail(fmt::format("{}x{}", width, height), "image size must be at least 1x1, got");
  return MakeRingRig(options);
}

}  // namespace markerless

namespace markerless {

Eigen::Vector3d RigGazePoint(const Rig& rig) {
  MARKERLESS_CHECK(rig.NumCameras() >= 2, "the gaze point needs at least 2 cameras, the rig has {}",
                   rig.NumCameras());
  // Least squares over the optical axes x = c + s d: minimise sum_k |(I - d_k d_k^T)(p - c_k)|^2,
  // i.e. solve (sum_k P_k) p = sum_k P_k c_k with P_k = I - d_k d_k^T.
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d right = Eigen::Vector3d::Zero();
  for (const Camera& camera : rig.cameras) {
    const Eigen::Vector3d d = camera.ViewDirectionInWorld();
    const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - d * d.transpose();
    normal += projector;
    right += projector * camera.CentreInWorld();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(normal, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d singular = svd.singularValues();
  MARKERLESS_CHECK(singular(2) > 1e-6 * singular(0),
                   "the cameras' optical axes are (nearly) parallel: no single gaze point");
  return svd.solve(right);
}

}  // namespace markerless
