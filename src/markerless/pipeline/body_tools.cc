#include "markerless/pipeline/body_tools.h"

#include <algorithm>
#include <filesystem>
#include <numbers>
#include <optional>
#include <tuple>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "markerless/body/body_builders.h"
#include "markerless/body/body_proportions.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/camera/camera.h"
#include "markerless/image/image_io.h"
#include "markerless/io/asf_amc.h"
#include "markerless/io/body_file.h"
#include "markerless/io/bvh.h"
#include "markerless/io/calibration_io.h"
#include "markerless/io/capture.h"
#include "markerless/io/mesh_io.h"
#include "markerless/io/motion_io.h"
#include "markerless/pipeline/motion_input.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/render/mesh_painter.h"
#include "markerless/util/data_path.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

namespace {

nlohmann::json SkeletonSummary(const Skeleton& skeleton) {
  nlohmann::json json;
  json["joints"] = skeleton.NumJoints();
  json["channels"] = skeleton.NumChannels();
  json["height_m"] = SkeletonHeight(skeleton);
  // The lengths eval compares and fit-body estimates (body/body_proportions.h), where the
  // skeleton names the evaluation joints.
  try {
    const SkeletonMeasurements m = MeasureSkeleton(skeleton);
    nlohmann::json proportions;
    proportions["stature"] = m.stature_m;
    for (int s = 0; s < kNumBodySegments; ++s)
      proportions[BodySegmentName(static_cast<BodySegment>(s))] = m.length_m[s];
    json["proportions_m"] = proportions;
  } catch (const InvalidInputError&) {
  }
  return json;
}

int MaxInfluences(const SkinWeights& weights) {
  int most = 0;
  for (int v = 0; v < weights.NumVertices(); ++v)
    most = std::max(most, weights.offsets[v + 1] - weights.offsets[v]);
  return most;
}

nlohmann::json BodySummary(const BodyModel& body) {
  nlohmann::json json = SkeletonSummary(body.skeleton);
  json["name"] = body.name;
  json["dof"] = body.layout.Size();
  json["vertices"] = body.skin.NumVertices();
  json["triangles"] = body.skin.NumTriangles();
  json["max_influences"] = MaxInfluences(body.skin.weights);
  return json;
}

// The tracking DOF of a skeleton as "dof", or, for a skeleton without the joints the tracking
// layout needs (not a humanoid, or names of no known convention), "tracking_layout" saying why:
// such a file is still summarised.
void AddTrackingDof(const Skeleton& skeleton, nlohmann::json* json) {
  try {
    (*json)["dof"] = MakeTrackingLayout(skeleton).Size();
  } catch (const InvalidInputError& error) {
    (*json)["tracking_layout"] = fmt::format("none: {}", error.what());
  }
}

// One line per camera: "name WxH fx=.. centre=(x, y, z) m".
nlohmann::json CameraLines(const Rig& rig) {
  nlohmann::json lines = nlohmann::json::array();
  for (const Camera& camera : rig.cameras) {
    const Eigen::Vector3d centre = camera.CentreInWorld();
    lines.push_back(fmt::format("{} {}x{} fx={:.1f} fy={:.1f} distortion={} centre=({:.3f}, {:.3f}, {:.3f}) m",
                                camera.name, camera.width, camera.height, camera.fx, camera.fy,
                                camera.HasDistortion() ? "yes" : "no", centre.x(), centre.y(),
                                centre.z()));
  }
  return lines;
}

nlohmann::json CaptureSummary(const std::filesystem::path& dir) {
  const Capture capture = Capture::Open(dir);
  const CaptureManifest& manifest = capture.manifest();
  nlohmann::json json;
  json["kind"] = "capture";
  json["frames"] = capture.NumFrames();
  json["frame_rate_hz"] = manifest.frame_rate_hz;
  json["frames_stored_as"] = manifest.frames.kind;
  json["background_frames"] = capture.NumBackgroundFrames();
  json["background_periods"] = manifest.background_periods;
  json["world_up"] = fmt::format("({}, {}, {})", manifest.world_up.x(), manifest.world_up.y(),
                                 manifest.world_up.z());
  json["cameras"] = CameraLines(capture.rig());
  nlohmann::json truth = nlohmann::json::array();
  if (!manifest.ground_truth_motion.empty()) truth.push_back("motion");
  if (!manifest.ground_truth_joints.empty()) truth.push_back("joints");
  if (capture.HasGroundTruthMasks()) truth.push_back("masks");
  json["ground_truth"] = truth;
  json["segmentation_masks"] = manifest.masks.present();
  for (const char* key : {"tool", "seed", "motion", "body", "rig"}) {
    const auto it = manifest.provenance.find(key);
    if (it != manifest.provenance.end()) json[std::string("source_") + key] = it->second;
  }
  return json;
}

bool IsCalibrationPath(const std::filesystem::path& path) {
  try {
    DetectCalibrationFormat(path, /*for_writing=*/false);
    return true;
  } catch (const InvalidInputError&) {
    return false;
  }
}

}  // namespace

bool BodyFileOptions::Check(std::string* why) const {
  const std::string extension = LowerExtension(out);
  if (out.empty() || (extension != ".glb" && extension != ".gltf")) {
    if (why)
      *why = out.empty() ? std::string("no output file given")
                         : fmt::format("the body file '{}' must end in .glb or .gltf", out.string());
    return false;
  }
  return true;
}

BodyModel BuildBodyFile(const BodyFileOptions& options) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  if (std::filesystem::exists(options.out) && !options.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                     options.out.string());
  const Skeleton skeleton = LoadSkeletonSpec(options.skeleton, options.source);
  BodyModel body = BuildBody(skeleton, options.body, options.source);
  SaveBody(options.out, body);
  return body;
}

nlohmann::json SummariseFile(const std::filesystem::path& path,
                             const std::filesystem::path& skeleton_for_amc) {
  const std::string extension = LowerExtension(path);
  nlohmann::json json;
  const bool is_capture =
      (std::filesystem::is_directory(path) && std::filesystem::exists(path / std::filesystem::path(kCaptureManifestFile))) ||
      path.filename() == std::filesystem::path(kCaptureManifestFile);
  if (is_capture) {
    json = CaptureSummary(std::filesystem::is_directory(path) ? path : path.parent_path());
  } else if (IsCalibrationPath(path)) {
    const CalibrationFormat format = DetectCalibrationFormat(path, /*for_writing=*/false);
    const Rig rig = ReadCalibration(path, format);
    json["kind"] = fmt::format("calibration ({})", CalibrationFormatName(format));
    json["cameras"] = CameraLines(rig);
  } else if (extension == ".asf") {
    const AsfData asf = ReadAsf(path);
    json = SkeletonSummary(asf.skeleton);
    json["kind"] = "ASF skeleton";
    json["name"] = asf.name;
    json["length_scale"] = asf.units.length_scale;
    json["angles"] = asf.units.degrees ? "degrees" : "radians";
    AddTrackingDof(asf.skeleton, &json);
  } else if (extension == ".amc") {
    MARKERLESS_REQUIRE(!skeleton_for_amc.empty(),
                     "{}: an AMC motion needs its ASF skeleton (--skeleton)", path.string());
    const AsfData asf = ReadAsf(skeleton_for_amc);
    const Motion motion = ReadAmc(path, asf);
    json = SkeletonSummary(asf.skeleton);
    json["kind"] = "AMC motion";
    json["frames"] = motion.NumFrames();
    json["frame_rate_hz"] = 1.0 / motion.frame_time;
    json["duration_s"] = motion.NumFrames() * motion.frame_time;
    AddTrackingDof(asf.skeleton, &json);
  } else if (extension == ".bvh") {
    const BvhData bvh = ReadBvh(path);
    json = SkeletonSummary(bvh.skeleton);
    json["kind"] = "BVH motion";
    json["frames"] = bvh.motion.NumFrames();
    json["frame_rate_hz"] = 1.0 / bvh.motion.frame_time;
    json["duration_s"] = bvh.motion.NumFrames() * bvh.motion.frame_time;
    json["metres_per_unit"] = bvh.metres_per_unit;
    AddTrackingDof(bvh.skeleton, &json);
  } else if (extension == ".glb" || extension == ".gltf") {
    json = BodySummary(LoadBody(path));
    json["kind"] = "body model (glTF)";
  } else if (extension == ".obj" || extension == ".fbx" || extension == ".dae") {
    const BodyModel mesh = ImportMesh(path);
    json["kind"] = "mesh";
    json["vertices"] = mesh.skin.NumVertices();
    json["triangles"] = mesh.skin.NumTriangles();
    json["bones"] = mesh.skeleton.NumJoints();
    json["weighted"] = !mesh.skin.weights.joints.empty();
  } else {
    MARKERLESS_THROW(
        InvalidInputError,
        "{}: unsupported file type '{}' (known: .asf .amc .bvh .glb .gltf .obj .fbx .dae, "
        "calibration files .yml .yaml .json .toml .qca.txt or an EasyMocap folder, a capture "
        "folder with capture.json)",
        path.string(), extension);
  }
  json["file"] = path.string();
  return json;
}

std::string FormatSummary(const nlohmann::json& summary) {
  std::string text;
  // "file" and "kind" first, then the rest in key order.
  for (const char* key : {"file", "kind"})
    if (summary.contains(key))
      text += fmt::format("{:>18}: {}\n", key, summary[key].get<std::string>());
  for (const auto& [key, value] : summary.items()) {
    if (key == "file" || key == "kind") continue;
    if (value.is_array() && !value.empty() && value[0].is_string()) {  // one item per line
      for (std::size_t i = 0; i < value.size(); ++i)
        text += fmt::format("{:>18}: {}\n", i == 0 ? key : "", value[i].get<std::string>());
      continue;
    }
    const std::string shown = value.is_string() ? value.get<std::string>() : value.dump();
    text += fmt::format("{:>18}: {}\n", key, shown);
  }
  return text;
}

bool PoseOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (out.empty()) return fail("no output prefix given");
  int width = 0, height = 0;
  try {
    std::tie(width, height) = ParseImageSize(size);
  } catch (const InvalidInputError& error) {
    return fail(error.what());
  }
  if (width > 8192 || height > 8192)
    return fail(fmt::format("image size {}x{} is not in 1..8192", width, height));
  if (view != "front" && view != "side" && view != "top" && view != "camera")
    return fail(fmt::format("view '{}' is not front, side, top or camera", view));
  return true;
}

PoseResult WritePose(const PoseOptions& options) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  const auto [width, height] = ParseImageSize(options.size);
  PoseResult result;
  result.obj_path = options.out;
  result.obj_path += ".obj";
  result.png_path = options.out;
  result.png_path += ".png";
  for (const std::filesystem::path& path : {result.obj_path, result.png_path})
    if (std::filesystem::exists(path) && !options.overwrite)
      MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                       path.string());
  const bool built_in = IsBuiltInSkinSpec(options.body);
  // Flags that would otherwise be silently ignored.
  MARKERLESS_REQUIRE(options.skeleton.empty() || built_in || !options.motion.empty(),
                   "--skeleton '{}' is the ASF of an --motion M.amc, or the skeleton of a "
                   "built-in skin without --motion (a body file has its skeleton)",
                   options.skeleton);
  MARKERLESS_REQUIRE(options.frame == 0 || !options.motion.empty(),
                   "--frame {} needs a --motion (without one the body is shown at its bind pose)",
                   options.frame);
  // The motion (if any) decides the skeleton of built-in bodies; its frame is checked before
  // the body is built.
  std::optional<SkeletonMotion> motion;
  if (!options.motion.empty()) {
    motion = ReadMotionInput(MotionInput{.motion = options.motion, .skeleton = options.skeleton});
    MARKERLESS_REQUIRE(options.frame >= 0 && options.frame < motion->motion.NumFrames(),
                     "frame {} is outside the motion's {} frames (0-based)", options.frame,
                     motion->motion.NumFrames());
  }
  BodyModel body;
  if (built_in) {
    const Skeleton skeleton =
        motion ? motion->skeleton
               : LoadSkeletonSpec(options.skeleton.empty() ? "humanoid" : options.skeleton,
                                  options.source);
    body = BuildBody(skeleton, options.body, options.source);
  } else {
    body = LoadBody(options.body);
    MARKERLESS_REQUIRE(
        body.skeleton.NumJoints() > 0 && body.skin.weights.NumVertices() == body.skin.NumVertices(),
        "'{}' is a mesh without a skeleton and skin weights, not a body: build one "
        "with `markerless body --body {} --out BODY.glb`",
        options.body, options.body);
  }
  Eigen::VectorXd frame = body.bind_frame;
  if (motion) {
    CheckSameSkeleton(body.skeleton, motion->skeleton);
    frame = motion->motion.Frame(options.frame);
  }
  const SkinningModel model(body);
  SkinningScratch scratch(model);
  PoseSkin(model, frame, &scratch);

  PaintOptions paint;
  paint.width = width;
  paint.height = height;
  paint.draw_skeleton = options.draw_skeleton;
  const std::vector<WorldSegment> bones = SkeletonBones(body.skeleton, scratch.world_from_joint);
  RgbImage picture;
  if (options.view == "camera") {
    // A 30-degree camera in front of the body (+Z side), slightly above its centre, far enough
    // that the body's bounding sphere fits the smaller image dimension.
    Eigen::Vector3d low = Eigen::Vector3d::Constant(1e30), high = -low;
    for (const Eigen::Vector3f& v : scratch.vertices) {
      low = low.cwiseMin(v.cast<double>());
      high = high.cwiseMax(v.cast<double>());
    }
    const Eigen::Vector3d centre = 0.5 * (low + high);
    const double radius = 0.5 * (high - low).norm();
    const double horizontal_fov = 30.0 * std::numbers::pi / 180.0;
    const double smaller_fov =
        2.0 * std::atan(std::tan(horizontal_fov / 2) *
                        std::min(1.0, double(height) / width));
    const double distance = 1.05 * radius / std::sin(smaller_fov / 2);
    const Eigen::Vector3d eye = centre + distance * Eigen::Vector3d(0.0, 0.15, 1.0).normalized();
    const Camera camera = MakeLookAtCamera("front", width, height, horizontal_fov,
                                           eye, centre, Eigen::Vector3d::UnitY());
    picture = PaintMesh(camera, scratch.vertices, model.triangles(), paint, bones);
  } else {
    picture =
        PaintMeshOrthographic(scratch.vertices, model.triangles(), options.view, paint, bones);
  }
  result.num_vertices = model.NumVertices();
  result.num_triangles = static_cast<int>(model.triangles().size());
  WriteObj(result.obj_path, scratch.vertices, model.triangles());
  try {
    WritePng(result.png_path, picture);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(result.obj_path, ignored);  // write both files or neither
    throw;
  }
  return result;
}

BodySourceOptions MakeBodySourceOptions(const TrackingLayoutOptions& layout,
                                        const std::filesystem::path& makehuman_dir) {
  BodySourceOptions source;
  source.layout = layout;
  source.makehuman_dir = makehuman_dir;
  if (source.makehuman_dir.empty()) {
    const std::optional<std::filesystem::path> data = SharedDataDir();
    source.makehuman_dir = (data ? *data : SharedDataDirSetting()) / "makehuman";
  }
  return source;
}

}  // namespace markerless
