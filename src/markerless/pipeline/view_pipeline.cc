#include "markerless/pipeline/view_pipeline.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <cmath>
#include <optional>
#include <ostream>

#include "markerless/eval/evaluation.h"
#include "markerless/io/body_file.h"
#include "markerless/io/capture.h"
#include "markerless/io/result_exports.h"
#include "markerless/io/tracking_result.h"
#include "markerless/util/base64.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

Json Point(const Eigen::Vector3d& p) { return Json::array({p.x(), p.y(), p.z()}); }

std::string EscapeHtml(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else out += c;
  }
  return out;
}

// The page: controls, the data, the script. The data is JSON of numbers, names and base64, so
// "</" cannot occur in it except inside names, which are escaped.
std::string Page(const std::string& title, const std::string& data_json) {
  std::string safe = data_json;
  for (std::size_t at = safe.find("</"); at != std::string::npos; at = safe.find("</", at + 3))
    safe.replace(at, 2, "<\\/");
  return fmt::format(R"(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{0} — markerless view</title>
<style>
  html, body {{ margin: 0; height: 100%; background: #20242a; color: #ddd; font: 14px sans-serif; }}
  #view {{ position: absolute; top: 0; left: 0; right: 0; bottom: 48px; }}
  #bar {{ position: absolute; left: 0; right: 0; bottom: 0; height: 48px; display: flex;
          align-items: center; gap: 8px; padding: 0 12px; background: #15181c; }}
  #frame {{ flex: 1; }}
  button {{ min-width: 56px; }}
</style>
</head>
<body>
<div id="view"></div>
<div id="bar">
  <button id="play">play</button><button id="prev">&lt;</button><button id="next">&gt;</button>
  <input id="frame" type="range" min="0" max="0" value="0" step="1">
  <span id="label"></span>
</div>
<script id="markerless-data" type="application/json">{1}</script>
<script type="module">{2}</script>
</body>
</html>
)",
                     EscapeHtml(title), safe, kViewerBundle);
}

}  // namespace

std::string ViewPipelineSummary::ToString() const {
  return fmt::format("wrote {} ({:.1f} MB): {} frames, {} camera frusta, {}", out.string(),
                     bytes / 1e6, frames, cameras,
                     truth ? "ground truth and per-frame errors" : "no ground truth");
}

ViewPipelineSummary RunViewPipeline(const ViewPipelineOptions& options) {
  MARKERLESS_REQUIRE(!options.result.empty(), "no result folder given");
  ViewPipelineSummary summary;
  summary.out = options.out.empty() ? options.result / "view.html" : options.out;
  MARKERLESS_REQUIRE(LowerExtension(summary.out) == ".html", "--out {}: the page ends in .html",
                     summary.out.string());
  MARKERLESS_REQUIRE(options.overwrite || !fs::exists(summary.out),
                     "{} exists; give --overwrite to replace it", summary.out.string());
  const TrackingResult result = ReadTrackingResult(options.result);
  MARKERLESS_REQUIRE(result.info.frame_count > 0, "{} has no tracked frames to show",
                     (options.result / kTrackingResultFile).string());
  summary.frames = result.info.frame_count;

  // The capture, when it opens: cameras, truth, the up direction.
  std::optional<Capture> capture;
  const fs::path capture_dir = options.capture.empty() ? result.info.capture : options.capture;
  try {
    capture.emplace(Capture::Open(capture_dir));
  } catch (const Error& error) {
    if (!options.capture.empty()) throw;
    summary.warnings.push_back(fmt::format(
        "the result's capture {} does not open ({}): the page shows the body alone",
        capture_dir.string(), error.what()));
    spdlog::warn("{}", summary.warnings.back());
  }
  Eigen::Vector3d world_up = Eigen::Vector3d::UnitY();
  if (result.info.world_up) world_up = *result.info.world_up;
  else if (capture) world_up = capture->manifest().world_up;
  const Eigen::Matrix3d page_from_world = RotationTakingUpTo(world_up, Eigen::Vector3d::UnitY());

  // The animated body, as the glTF export writes it (in memory).
  const std::string glb = AnimatedBodyGlb(result.body, ResultAnimation(result, world_up));

  Json data;
  data["title"] = options.result.filename().string();
  data["frame_rate_hz"] = result.info.frame_rate_hz;
  data["frames"] = result.frames;
  data["glb"] = EncodeBase64(glb);
  data["joint_names"] = EvalJointNames();
  data["truth"] = nullptr;
  data["errors_mm"] = nullptr;
  data["cameras"] = Json::array();
  if (capture) {
    for (const Camera& camera : capture->rig().cameras) {
      Json corners = Json::array();
      for (const Eigen::Vector2d& pixel :
           {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(camera.width - 0.5, -0.5),
            Eigen::Vector2d(camera.width - 0.5, camera.height - 0.5),
            Eigen::Vector2d(-0.5, camera.height - 0.5)})
        corners.push_back(Point(page_from_world * camera.Unproject(pixel, 0.4)));
      data["cameras"].push_back({{"name", camera.name},
                                 {"centre", Point(page_from_world * camera.CentreInWorld())},
                                 {"corners", corners}});
    }
    summary.cameras = capture->NumCameras();
    std::optional<GroundTruthJoints> truth = capture->ReadGroundTruthJoints();
    if (truth && result.frames.back() >= truth->NumFrames()) {
      summary.warnings.push_back(fmt::format(
          "the result's frames {}..{} go past the capture's {} frames: no ground truth shown",
          result.frames.front(), result.frames.back(), truth->NumFrames()));
      spdlog::warn("{}", summary.warnings.back());
      truth.reset();
    }
    if (truth) {
      // Errors as `markerless eval` defines them: joints matched by name, frames whose truth is
      // missing excluded (null).
      const Evaluation evaluation =
          EvaluateJoints(*truth, result.joints, result.info.first_frame, {}, "ground truth",
                         "the result's joints");
      const std::array<int, kNumEvalJoints> truth_index =
          FindEvalJoints(truth->joint_names, "ground truth");
      Json frames = Json::array(), errors = Json::array();
      for (int k = 0; k < summary.frames; ++k) {
        Json row = Json::array();
        for (int index : truth_index) {
          const Eigen::Vector3d& p = truth->positions[result.frames[k]][index];
          row.push_back(p.allFinite() ? Point(page_from_world * p) : Json(nullptr));
        }
        frames.push_back(row);
        const FrameEvaluation& frame = evaluation.frames[k];
        errors.push_back(frame.evaluated ? Json(frame.mpjpe_mm) : Json(nullptr));
      }
      data["truth"] = frames;
      data["errors_mm"] = errors;
      summary.truth = true;
    }
  }
  const std::string page = Page(data["title"].get<std::string>(), data.dump());
  WriteFileAtomically(summary.out, [&](std::ostream& out) { out << page; });
  summary.bytes = fs::file_size(summary.out);
  return summary;
}

}  // namespace markerless
