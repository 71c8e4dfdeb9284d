#include "markerless/pipeline/body_fit_pipeline.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <cmath>
#include <vector>

#include "markerless/body/body_proportions.h"
#include "markerless/io/body_file.h"
#include "markerless/pipeline/body_tools.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// Foreground pixels (>= 128) on the outermost rows or columns of a mask.
bool TouchesBorder(const GrayImage& mask) {
  const int w = mask.width, h = mask.height;
  for (int x = 0; x < w; ++x)
    if (mask.at(x, 0) >= 128 || mask.at(x, h - 1) >= 128) return true;
  for (int y = 0; y < h; ++y)
    if (mask.at(0, y) >= 128 || mask.at(w - 1, y) >= 128) return true;
  return false;
}

Json MeasurementsJson(const SkeletonMeasurements& m) {
  Json json;
  json["stature_m"] = m.stature_m;
  for (int s = 0; s < kNumBodySegments; ++s)
    json[BodySegmentName(static_cast<BodySegment>(s))] = m.length_m[s];
  return json;
}

}  // namespace

bool BodyFitSettings::Check(std::string* why) const {
  const auto fail = [why](std::string text) {
    if (why) *why = std::move(text);
    return false;
  };
  if (skeleton.empty()) return fail("no template skeleton given");
  if (skin.empty()) return fail("no template skin given");
  if (!(std::isfinite(span_s) && span_s > 0))
    return fail(fmt::format("fit span {} s is not positive", span_s));
  return fit.Check(why);
}

BodyModel BuildTemplateBody(const BodyFitSettings& settings, const BodySourceOptions& options) {
  BodySourceOptions source = options;
  source.align_hinges = true;  // the fitted body is tracked with
  if (!settings.joint_map.empty()) source.joint_map = settings.joint_map;
  const Skeleton skeleton = LoadSkeletonSpec(settings.skeleton, source);
  try {
    MeasureSkeleton(skeleton);
  } catch (const InvalidInputError& error) {
    MARKERLESS_THROW(InvalidInputError,
                     "template skeleton {} is not a humanoid the fit can scale: {}",
                     settings.skeleton, error.what());
  }
  return BuildBody(skeleton, settings.skin, source);
}

BodyFitReport FitBodyToCapture(const Capture& capture, MaskSource* masks,
                               const BodyModel& template_body, int first_frame, int last_frame,
                               const BodyFitSettings& settings, const AnnealingOptions& annealing,
                               const EnergyOptions& energy, const ObservationOptions& observation) {
  if (std::string why; !settings.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  BodyFitOptions fit = settings.fit;
  fit.span_frames = std::max(
      0, static_cast<int>(std::lround(settings.span_s * capture.manifest().frame_rate_hz)) - 1);
  const std::vector<std::string> names = capture.rig().Names();
  std::vector<std::vector<int>> border_frames(capture.NumCameras());
  GrayImage mask;
  const FrameObserver observe = [&](int frame, FrameObservations* observations) {
    observations->views.resize(capture.NumCameras());
    for (int c = 0; c < capture.NumCameras(); ++c) {
      masks->Read(c, frame, &mask);
      if (TouchesBorder(mask)) border_frames[c].push_back(frame);
      ViewObservation& view = observations->views[c];
      PrepareViewObservation(capture.rig().cameras[c], mask, observation, &view);
      view.camera_name = names[c];
    }
  };
  BodyFitReport report = FitBody(template_body, observe, first_frame, last_frame,
                                 capture.manifest().world_up, annealing, energy, fit);
  for (int c = 0; c < capture.NumCameras(); ++c)
    if (!border_frames[c].empty())
      spdlog::warn("fit-body: camera '{}': the silhouette touches the image border in {} of the "
                   "frames fitted on (first: frame {}); the person is partly outside the view "
                   "there and the proportions are less certain",
                   names[c], border_frames[c].size(), border_frames[c].front());
  return report;
}

std::string DescribeBodyFit(const BodyFitReport& report, const BodyModel& template_body) {
  const SkeletonMeasurements fitted = MeasureSkeleton(report.body.skeleton);
  const SkeletonMeasurements base = MeasureSkeleton(template_body.skeleton);
  std::string text = fmt::format("{:<16}{:>10}{:>12}{:>9}\n", "segment", "fitted mm", "template mm",
                                 "factor");
  text += fmt::format("{:<16}{:>10.0f}{:>12.0f}{:>9.3f}\n", "stature", fitted.stature_m * 1e3,
                      base.stature_m * 1e3, fitted.stature_m / base.stature_m);
  for (int s = 0; s < kNumBodySegments; ++s)
    text += fmt::format("{:<16}{:>10.0f}{:>12.0f}{:>9.3f}\n",
                        BodySegmentName(static_cast<BodySegment>(s)), fitted.length_m[s] * 1e3,
                        base.length_m[s] * 1e3, fitted.length_m[s] / base.length_m[s]);
  text += fmt::format("{:<16}{:>10}{:>12}{:>9.3f}", "girth", "", "", report.girth);
  return text;
}

bool BodyFitPipelineOptions::Check(std::string* why) const {
  const auto fail = [why](std::string text) {
    if (why) *why = std::move(text);
    return false;
  };
  if (capture.empty()) return fail("no capture folder given");
  if (out.empty()) return fail("no output body file given (--out subject.glb)");
  const std::string extension = LowerExtension(out);
  if (extension != ".glb" && extension != ".gltf")
    return fail(fmt::format("--out {}: a body file ends in .glb or .gltf", out.string()));
  if (masks == "truth")
    return fail("--masks truth would read the capture's ground truth; fit-body uses auto, "
                "capture or segment");
  if (!settings.Check(why)) return false;
  return annealing.Check(why);
}

std::string BodyFitPipelineSummary::ToString() const {
  return fmt::format(
      "fitted the body on frames {} ({} masks) in {:.1f} s ({} bodies tried, {} evaluations); "
      "energy {:.4f} (template proportions: {:.4f})\n{}\nwrote {} and {}",
      fmt::join(report.frames, ", "), masks, report.seconds, report.bodies_tried,
      report.evaluations, report.energy, report.template_energy, table, body_file.string(),
      report_file.string());
}

BodyFitPipelineSummary RunBodyFitPipeline(const BodyFitPipelineOptions& options) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  fs::path report_file = options.out;
  report_file.replace_extension(".json");
  for (const fs::path& file : {options.out, report_file})
    if (fs::exists(file) && !options.overwrite)
      MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it", file.string());
  const Capture capture = Capture::Open(options.capture, CaptureOpenOptions{.ground_truth = false});
  const FrameRange range = ParseFrameRange(options.frames, capture.NumFrames());
  CaptureSegmenterOptions segmenter = options.segmenter;
  segmenter.threads = options.annealing.threads;
  MaskSource masks(capture, options.masks, segmenter);
  const BodySourceOptions source = MakeBodySourceOptions(options.layout, options.makehuman_dir);
  const BodyModel template_body = BuildTemplateBody(options.settings, source);
  AnnealingOptions annealing = options.annealing;
  if (annealing.initial_stddev.size() == 0)
    annealing.initial_stddev = DefaultInitialStddev(template_body.layout, options.sigma);

  BodyFitPipelineSummary summary;
  summary.masks = masks.kind();
  summary.report = FitBodyToCapture(capture, &masks, template_body, range.first, range.last,
                                    options.settings, annealing, options.energy,
                                    options.observation);
  summary.table = DescribeBodyFit(summary.report, template_body);
  const BodyFitReport& report = summary.report;

  Json json;
  json["tool"] = "markerless fit-body";
  json["command_line"] = options.command_line;
  json["capture"] = fs::absolute(capture.dir()).lexically_normal().string();
  json["ground_truth"] = "not read";
  json["template"] = {{"skeleton", options.settings.skeleton}, {"skin", options.settings.skin}};
  json["masks"] = summary.masks;
  json["seed"] = options.annealing.seed;
  json["frames"] = report.frames;
  json["factors"]["overall"] = report.proportions.overall;
  for (int s = 0; s < kNumBodySegments; ++s)
    json["factors"][BodySegmentName(static_cast<BodySegment>(s))] = report.proportions.segment[s];
  json["factors"]["girth"] = report.girth;
  json["fitted_m"] = MeasurementsJson(MeasureSkeleton(report.body.skeleton));
  json["template_m"] = MeasurementsJson(MeasureSkeleton(template_body.skeleton));
  json["energy"] = report.energy;
  json["template_energy"] = report.template_energy;
  json["bodies_tried"] = report.bodies_tried;
  json["evaluations"] = report.evaluations;
  json["seconds"] = report.seconds;
  json["first_pose_seconds"] = report.start.seconds;
  // The report first: a body file without its report would say nothing of how it was made.
  WriteFileAtomically(report_file, [&](std::ostream& out) { out << json.dump(2) << "\n"; });
  SaveBody(options.out, report.body);
  summary.body_file = options.out;
  summary.report_file = report_file;
  return summary;
}

}  // namespace markerless
