#include "markerless/exe/track_command.h"

#include <CLI/CLI.hpp>
#include <Eigen/SVD>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <memory>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/exe/commands.h"
#include "markerless/image/image_io.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/bvh.h"
#include "markerless/io/capture.h"
#include "markerless/track/tracking_result.h"
#include "markerless/util/data_path.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/progress.h"
#include "markerless/util/staged_directory.h"
#include "markerless/util/timer.h"

namespace markerless {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kVersion = "0.1.0";
constexpr const char* kGroundTruthBody = "ground_truth/body.glb";

std::optional<int> ParseInt(std::string_view text) {
  int value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return value;
}

// The body the tracker uses, and a description of where it came from.
BodyModel LoadTrackingBody(const TrackCommandOptions& options, const Capture& capture,
                           std::string* description) {
  if (!IsBuiltInSkinSpec(options.body)) {
    MARKERLESS_CHECK(options.skeleton.empty(),
                     "--skeleton only applies to a built-in skin (procedural, cylinders, "
                     "makehuman), not to the body file '{}'",
                     options.body);
    *description = options.body;
    BodyModel body = LoadBody(options.body);
    body.Validate();
    return body;
  }
  BodySourceOptions source;
  source.layout = options.layout;
  source.makehuman_dir = options.makehuman_dir;
  if (source.makehuman_dir.empty()) {
    const std::optional<fs::path> data = SharedDataDir();
    source.makehuman_dir = (data ? *data : SharedDataDirSetting()) / "makehuman";
  }
  Skeleton skeleton;
  std::string skeleton_source;
  const fs::path truth_body = capture.dir() / kGroundTruthBody;
  if (!options.skeleton.empty()) {
    skeleton = LoadSkeletonSpec(options.skeleton, source);
    skeleton_source = options.skeleton;
  } else if (fs::exists(truth_body)) {
    skeleton = LoadBody(truth_body).skeleton;
    skeleton_source = kGroundTruthBody;
  } else if (!capture.manifest().ground_truth_motion.empty()) {
    skeleton = ReadBvh(capture.dir() / capture.manifest().ground_truth_motion).skeleton;
    skeleton_source = capture.manifest().ground_truth_motion;
  } else {
    MARKERLESS_THROW(InvalidInputError,
                     "--body {}: capture {} has no ground-truth skeleton ({} or a ground-truth "
                     "motion) to build it on; pass --skeleton SPEC or a body file",
                     options.body, capture.dir().string(), kGroundTruthBody);
  }
  *description = fmt::format("{} on the skeleton of {}", options.body, skeleton_source);
  return BuildBody(skeleton, options.body, source);
}

// Kabsch: the rigid motion x -> R x + t minimising sum |R a_i + t - b_i|^2.
Eigen::Isometry3d RigidAlignment(const std::array<Eigen::Vector3d, kNumEvalJoints>& a,
                                 const std::array<Eigen::Vector3d, kNumEvalJoints>& b) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (int i = 0; i < kNumEvalJoints; ++i) {
    ca += a[i] / kNumEvalJoints;
    cb += b[i] / kNumEvalJoints;
  }
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();  // H = sum (a_i - ca)(b_i - cb)^T
  for (int i = 0; i < kNumEvalJoints; ++i) h += (a[i] - ca) * (b[i] - cb).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  Eigen::Isometry3d b_from_a = Eigen::Isometry3d::Identity();
  b_from_a.linear() = svd.matrixV() * d * svd.matrixU().transpose();  // R = V D U^T
  b_from_a.translation() = cb - b_from_a.linear() * ca;
  return b_from_a;
}

// The base state moved rigidly onto the target joints through the root's channels, when the root
// has all three rotation and translation channels (else the base state unchanged):
//   world_from_root = T(offset + t) rest R(q);  after W = (R_w, t_w):
//   R(q') = rest^-1 R_w rest R(q),  t' = R_w (offset + t) + t_w - offset.
Eigen::VectorXd AlignedBaseState(const BodyModel& body, const EvalJointSet& eval_set,
                                 const std::array<Eigen::Vector3d, kNumEvalJoints>& target) {
  const Skeleton& skeleton = body.skeleton;
  Eigen::VectorXd frame = body.layout.base_frame;
  const Joint& root = skeleton.joint(0);
  std::array<std::optional<int>, 6> channel;
  for (int k = 0; k < 6; ++k) channel[k] = skeleton.FindChannel(0, static_cast<DofType>(k));
  if (!std::all_of(channel.begin(), channel.end(), [](const auto& c) { return c.has_value(); }))
    return body.layout.SelectState(frame);
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, frame, &world_from_joint);
  const Eigen::Isometry3d w = RigidAlignment(EvalJointPositions(eval_set, world_from_joint), target);
  const Eigen::Matrix3d rotation =
      root.parent_from_joint_rest.transpose() * w.linear() * root.parent_from_joint_rest *
      JointMotionRotation(root, frame.data() + skeleton.ChannelOffset(0));
  const Eigen::Vector3d angles = EulerFromRotation(rotation, root.rotation_order);
  for (int k = 0; k < 3; ++k) {
    const Axis axis = root.rotation_order.axes[k];
    frame[*channel[3 + static_cast<int>(axis)]] = angles[k];
  }
  Eigen::Vector3d t(frame[*channel[0]], frame[*channel[1]], frame[*channel[2]]);
  t = w.linear() * (root.offset_in_parent + t) + w.translation() - root.offset_in_parent;
  for (int k = 0; k < 3; ++k) frame[*channel[k]] = t[k];
  return body.layout.SelectState(frame);
}

// The capture's ground-truth joints of one frame, in EvalJoint order (matched by name).
std::array<Eigen::Vector3d, kNumEvalJoints> TruthJointsOfFrame(const GroundTruthJoints& truth,
                                                              int frame) {
  std::array<Eigen::Vector3d, kNumEvalJoints> points;
  for (int i = 0; i < kNumEvalJoints; ++i) {
    const std::string name = EvalJointName(static_cast<EvalJoint>(i));
    const auto it = std::find(truth.joint_names.begin(), truth.joint_names.end(), name);
    MARKERLESS_CHECK(it != truth.joint_names.end(),
                     "the capture's ground-truth joints lack evaluation joint '{}'", name);
    points[i] = truth.positions[frame][it - truth.joint_names.begin()];
  }
  return points;
}

// A state from a pose file: state.csv format (first row) or JSON {"dof": value}.
Eigen::VectorXd ReadInitialState(const fs::path& path, const DofLayout& layout) {
  const std::string extension = LowerExtension(path);
  if (extension == ".csv") {
    std::vector<int> frames;
    std::vector<Eigen::VectorXd> states;
    ReadStateCsv(path, layout, &frames, &states);
    if (states.empty()) throw ParseError(path.string(), 0, "no state row after the header");
    return states.front();
  }
  MARKERLESS_CHECK(extension == ".json", "--init {}: a pose file is .csv (state.csv format) or .json",
                   path.string());
  const std::string text = ReadFileToString(path);
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& error) {
    throw ParseError(path.string(), 0, fmt::format("malformed JSON: {}", error.what()));
  }
  if (!root.is_object())
    throw ParseError(path.string(), 0, "expected an object {\"<dof name>\": value, ...}");
  Eigen::VectorXd state = layout.SelectState(layout.base_frame);
  for (const auto& [key, value] : root.items()) {
    const auto it = std::find_if(layout.dofs.begin(), layout.dofs.end(),
                                 [&](const StateDof& dof) { return dof.name == key; });
    if (it == layout.dofs.end())
      throw ParseError(path.string(), 0,
                       fmt::format("'{}' is not a DOF of the body's layout (e.g. '{}')", key,
                                   layout.dofs.front().name));
    if (!value.is_number() || !std::isfinite(value.get<double>()))
      throw ParseError(path.string(), 0,
                       fmt::format("'{}': expected a finite number, got {}", key, value.dump()));
    state[it - layout.dofs.begin()] = value.get<double>();
  }
  return state;
}

// Reads the masks of one frame from the chosen source.
class MaskSource {
 public:
  MaskSource(const Capture& capture, const std::string& kind,
             const CaptureSegmenterOptions& segmenter_options)
      : capture_(capture) {
    kind_ = kind;
    if (kind_ == "auto") {
      if (capture.manifest().masks.present()) {
        kind_ = "capture";
      } else if (capture.NumBackgroundFrames() > 0) {
        kind_ = "segment";
      } else {
        MARKERLESS_THROW(InvalidInputError,
                         "capture {} has neither masks nor background frames: run `markerless "
                         "segment` on a capture with background frames, or add masks/ to it",
                         capture.dir().string());
      }
    }
    if (kind_ == "capture") {
      MARKERLESS_CHECK(capture.manifest().masks.present(),
                       "--masks capture: capture {} has no masks (capture.json \"masks\"); run "
                       "`markerless segment` first",
                       capture.dir().string());
    } else if (kind_ == "segment") {
      if (capture.NumBackgroundFrames() == 0)
        MARKERLESS_THROW(InvalidInputError,
                         "--masks segment: capture {} has no background frames to segment with",
                         capture.dir().string());
      segmenter_ = std::make_unique<CaptureSegmenter>(capture, segmenter_options);
    } else if (kind_ == "truth") {
      MARKERLESS_CHECK(capture.HasGroundTruthMasks(),
                       "--masks truth: capture {} has no ground-truth masks",
                       capture.dir().string());
    } else {
      MARKERLESS_THROW(InvalidInputError,
                       "--masks '{}': expected auto, capture, segment or truth", kind);
    }
  }

  const std::string& kind() const { return kind_; }

  void Read(int camera, int frame, GrayImage* mask) {
    if (kind_ == "capture") {
      *mask = ReadImageGray(capture_.FramePath(capture_.manifest().masks, camera, frame));
    } else if (kind_ == "truth") {
      *mask = capture_.ReadGroundTruthMask(camera, frame);
    } else {
      *mask = segmenter_->SegmentFrame(camera, frame);
    }
  }

 private:
  const Capture& capture_;
  std::string kind_;
  std::unique_ptr<CaptureSegmenter> segmenter_;
};

Json OptionsJson(const TrackCommandOptions& options, const AnnealedParticleFilter& filter,
                 const std::string& masks, const std::string& init, int first, int last) {
  const AnnealingOptions& a = filter.options();
  std::vector<double> stddev(a.initial_stddev.data(), a.initial_stddev.data() + a.initial_stddev.size());
  Json json;
  json["body"] = options.body;
  json["skeleton"] = options.skeleton;
  json["masks"] = masks;
  json["init"] = init;
  json["frames"] = fmt::format("{}:{}", first, last);
  json["particles"] = a.particles;
  json["layers"] = a.layers;
  json["survival_rate"] = a.survival_rate;
  json["temporal"] = TemporalModelName(a.temporal);
  json["hierarchical"] = a.hierarchical;
  json["seed"] = a.seed;
  json["threads"] = a.threads;
  json["initial_stddev"] = stddev;
  json["contour_weight"] = filter.energy().options().contour_weight;
  json["closed_mesh"] = filter.energy().render_options().closed_mesh;
  json["tracking_size"] = options.observation.tracking_size;
  json["contour_truncation"] = options.observation.contour_truncation;
  json["init_max_error_m"] = options.init_max_error_m;
  json["layout_ankles"] = options.layout.ankles;
  json["layout_wrists"] = options.layout.wrists;
  json["layout_spine"] = options.layout.spine;
  return json;
}

}  // namespace

std::pair<int, int> ParseTrackFrames(const std::string& spec, int frame_count) {
  MARKERLESS_CHECK(frame_count >= 1, "the capture has no frames");
  if (spec.empty()) return {0, frame_count - 1};
  int first = 0, last = 0;
  const std::size_t colon = spec.find(':');
  if (colon == std::string::npos) {
    const std::optional<int> n = ParseInt(spec);
    MARKERLESS_CHECK(n.has_value(), "--frames '{}': expected A:B (inclusive) or N", spec);
    MARKERLESS_CHECK(*n >= 1 && *n <= frame_count,
                     "--frames {}: the capture has {} frames (N must be 1..{})", spec, frame_count,
                     frame_count);
    return {0, *n - 1};
  }
  const std::optional<int> a = ParseInt(spec.substr(0, colon));
  const std::optional<int> b = ParseInt(spec.substr(colon + 1));
  MARKERLESS_CHECK(a.has_value() && b.has_value(), "--frames '{}': expected A:B (inclusive) or N",
                   spec);
  first = *a;
  last = *b;
  MARKERLESS_CHECK(0 <= first && first <= last && last < frame_count,
                   "--frames {}: out of range; the capture has {} frames (0..{}) and A <= B",
                   spec, frame_count, frame_count - 1);
  return {first, last};
}

std::string TrackCommandResult::ToString() const {
  std::string text = fmt::format(
      "tracked {} frames ({}..{}) in {:.1f} s ({:.2f} fps, {} evaluations); mean energy {:.4f}",
      frames, first_frame, first_frame + frames - 1, seconds, seconds > 0 ? frames / seconds : 0.0,
      evaluations, mean_energy);
  if (mean_joint_error_m)
    text += fmt::format("; joint error {:.1f} mm mean, {:.1f} mm worst frame",
                        *mean_joint_error_m * 1e3, *max_joint_error_m * 1e3);
  if (lost_frames) text += fmt::format("; lost at {} frames", lost_frames);
  if (empty_views) text += fmt::format("; {} empty views skipped", empty_views);
  text += fmt::format("; masks {}, init {}; result in {}", masks, init, result_dir.string());
  return text;
}

TrackCommandResult RunTrackImpl(const TrackCommandOptions& options,
                                const std::function<void(const TrackProgress&)>& progress) {
  MARKERLESS_CHECK(!options.capture.empty(), "no capture folder given");
  MARKERLESS_CHECK(!options.out.empty(), "no result folder given (--out)");
  if (std::string why; !options.annealing.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  if (std::string why; !options.sigma.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  if (std::string why; !options.energy.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  if (std::string why; !options.observation.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  MARKERLESS_CHECK(options.log_every >= 0, "--log-every {} is negative", options.log_every);
  MARKERLESS_CHECK(std::isfinite(options.init_max_error_m) && options.init_max_error_m > 0,
                   "init_max_error_m {} is not positive", options.init_max_error_m);
  // Cheap checks first: the output folder, then the capture.
  if (fs::exists(options.out) && !options.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                     options.out.string());
  const Capture capture = Capture::Open(options.capture);
  const auto [first_frame, last_frame] = ParseTrackFrames(options.frames, capture.NumFrames());
  const int total = last_frame - first_frame + 1;
  CaptureSegmenterOptions segmenter_options = options.segmenter;
  segmenter_options.threads = options.annealing.threads;
  MaskSource masks(capture, options.masks, segmenter_options);

  TrackCommandResult result;
  result.masks = masks.kind();
  result.first_frame = first_frame;
  const BodyModel body = LoadTrackingBody(options, capture, &result.body);
  const std::optional<GroundTruthJoints> truth = capture.ReadGroundTruthJoints();
  std::optional<EvalJointSet> eval_set;
  try {
    eval_set = MakeEvalJointSet(body.skeleton);
  } catch (const InvalidInputError& error) {
    MARKERLESS_THROW(InvalidInputError, "body {}: its skeleton has no evaluation joints: {}",
                     result.body, error.what());
  }
  AnnealingOptions annealing = options.annealing;
  if (annealing.initial_stddev.size() == 0)
    annealing.initial_stddev = DefaultInitialStddev(body.layout, options.sigma);
  AnnealedParticleFilter filter(body, annealing, options.energy);

  // Initial state (all but `standing`, which needs the first frame's observations).
  std::string init = options.init;
  if (init.empty()) init = truth ? "truth" : "standing";
  std::optional<Eigen::VectorXd> initial_state;
  if (init == "truth") {
    MARKERLESS_CHECK(truth.has_value(), "--init truth: capture {} has no ground-truth joints",
                     capture.dir().string());
    const auto target = TruthJointsOfFrame(*truth, first_frame);
    for (int i = 0; i < kNumEvalJoints; ++i)
      MARKERLESS_CHECK(target[i].allFinite(),
                       "--init truth: the ground truth of frame {} of capture {} lacks joint '{}' "
                       "(missing); start at another frame (--frames) or use --init standing",
                       first_frame, capture.dir().string(), EvalJointName(static_cast<EvalJoint>(i)));
    const Eigen::VectorXd start = AlignedBaseState(body, *eval_set, target);
    StateFitSummary fit;
    initial_state = FitStateToPositions(body.skeleton, body.layout, *eval_set, target, start,
                                        StateFitOptions{.max_iterations = 100}, &fit);
    result.init_error_m = fit.final_mean_error_m;
    if (fit.final_mean_error_m > options.init_max_error_m)
      MARKERLESS_THROW(InvalidInputError,
                       "body {}: its skeleton cannot be matched to the ground truth of capture {}: "
                       "fitted to the ground-truth joints of frame {}, the mean joint error is "
                       "{:.1f} mm (max {:.1f} mm) > {:.0f} mm; use a body with the subject's "
                       "skeleton (e.g. --body procedural on the capture's ground truth) or "
                       "--init standing",
                       result.body, capture.dir().string(), first_frame,
                       fit.final_mean_error_m * 1e3, fit.final_max_error_m * 1e3,
                       options.init_max_error_m * 1e3);
  } else if (init != "standing") {
    initial_state = ReadInitialState(init, body.layout);
  }
  if (initial_state) filter.Initialise(*initial_state);  // InvalidInputError outside the limits
  result.init = init == "truth" || init == "standing" ? init : "file";

  // Everything is valid: stage the output.
  StagedDirectory staged(options.out, options.overwrite);
  TrackingResult tracked;
  tracked.info.capture = fs::absolute(capture.dir()).lexically_normal();
  tracked.info.first_frame = first_frame;
  tracked.info.frame_rate_hz = capture.manifest().frame_rate_hz;
  tracked.info.options_json = OptionsJson(options, filter, result.masks, init, first_frame, last_frame).dump();
  tracked.info.provenance = {{"tool", "markerless track"},
                             {"version", kVersion},
                             {"command_line", options.command_line},
                             {"seed", std::to_string(options.annealing.seed)},
                             {"body", result.body},
                             {"masks", result.masks},
                             {"init", init}};
  if (result.init == "truth")
    tracked.info.provenance["init_error_mm"] = fmt::format("{:.3f}", result.init_error_m * 1e3);
  tracked.body = body;
  tracked.states.reserve(total);
  tracked.frames.reserve(total);
  tracked.log.reserve(total);

  const std::vector<std::string> names = capture.rig().Names();
  FrameObservations observations;
  observations.views.resize(capture.NumCameras());
  GrayImage mask;
  double energy_sum = 0, joint_error_sum = 0, joint_error_max = 0;
  int joint_error_frames = 0;  // frames with complete ground truth
  JointTransforms world_from_joint;
  Eigen::VectorXd frame_values;
  const Timer timer;
  const auto write = [&](bool complete) {
    tracked.info.complete = complete;
    WriteTrackingResult(staged.staging(), tracked);
    staged.Commit();
  };
  try {
    for (int frame = first_frame; frame <= last_frame; ++frame) {
      for (int c = 0; c < capture.NumCameras(); ++c) {
        masks.Read(c, frame, &mask);
        ViewObservation& view = observations.views[c];
        PrepareViewObservation(capture.rig().cameras[c], mask, options.observation, &view);
        view.camera_name = names[c];
        // The tracker warns about each empty view, naming camera and frame.
        if (!view.usable) ++result.empty_views;
      }
      if (frame == first_frame && !initial_state) {
        filter.InitialiseStanding(observations, capture.manifest().world_up);
      }
      FrameEstimate estimate;
      if (observations.NumUsable() == 0 && !tracked.states.empty()) {
        // Nothing to track from (every mask empty, e.g. the person left the rig's view): keep
        // the previous frame's pose, flagged lost, and go on with the next frame.
        spdlog::warn("frame {}: every view's mask is empty; keeping the previous pose (frame "
                     "flagged lost)",
                     frame);
        const FrameEstimate previous_like = [&] {
          FrameEstimate e;
          e.frame = frame;
          e.state = tracked.states.back();
          e.best_state = e.state;
          e.energy = e.best_energy = tracked.log.back().energy;
          e.lost = true;
          return e;
        }();
        estimate = previous_like;
      } else {
        estimate = filter.Track(observations, frame);  // warns when tracking is lost
      }
      tracked.frames.push_back(frame);
      tracked.states.push_back(estimate.state);
      TrackingLogRow& row = tracked.log.emplace_back();
      row.frame = frame;
      row.energy = estimate.energy;
      row.best_energy = estimate.best_energy;
      row.silhouette = estimate.terms.silhouette;
      row.contour = estimate.terms.contour;
      row.views = estimate.terms.views;
      row.evaluations = estimate.evaluations;
      row.seconds = estimate.seconds;
      row.lost = estimate.lost;
      for (const LayerStats& layer : estimate.layers) {
        row.ess.push_back(layer.ess);
        row.lambda.push_back(layer.lambda);
      }
      energy_sum += estimate.energy;
      result.evaluations += estimate.evaluations;
      result.lost_frames += estimate.lost ? 1 : 0;
      ++result.frames;
      std::optional<double> joint_error;
      const bool truth_complete = truth && [&] {
        for (const Eigen::Vector3d& p : TruthJointsOfFrame(*truth, frame))
          if (!p.allFinite()) return false;  // a missing joint: no error for this frame
        return true;
      }();
      if (truth_complete) {
        body.layout.FrameFromState(estimate.state, &frame_values);
        ComputeJointTransforms(body.skeleton, frame_values, &world_from_joint);
        joint_error = MeanEvalJointError(EvalJointPositions(*eval_set, world_from_joint),
                                         TruthJointsOfFrame(*truth, frame));
        joint_error_sum += *joint_error;
        ++joint_error_frames;
        joint_error_max = std::max(joint_error_max, *joint_error);
      }
      if (options.log_every > 0 && result.frames % options.log_every == 0)
        spdlog::info("frame {}: E {:.4f} (silhouette {:.4f}, contour {:.4f}, {} views){}", frame,
                     estimate.energy, estimate.terms.silhouette, estimate.terms.contour,
                     estimate.terms.views,
                     joint_error ? fmt::format(", joint error {:.1f} mm", *joint_error * 1e3) : "");
      if (progress)
        progress(TrackProgress{result.frames, total, frame, estimate.energy, estimate.lost});
    }
  } catch (...) {
    // Keep what was computed: the frames tracked so far, marked incomplete.
    if (!tracked.states.empty()) {
      try {
        write(false);
        spdlog::error("tracking failed after {} frames ({}..{}); they are in {} "
                      "(result.json \"complete\": false)",
                      tracked.states.size(), first_frame, tracked.frames.back(),
                      options.out.string());
      } catch (const std::exception& error) {
        spdlog::error("could not write the partial result: {}", error.what());
      }
    }
    throw;
  }
  result.seconds = timer.ElapsedSeconds();
  result.mean_energy = result.frames ? energy_sum / result.frames : 0.0;
  if (truth && joint_error_frames > 0) {
    result.mean_joint_error_m = joint_error_sum / joint_error_frames;
    result.max_joint_error_m = joint_error_max;
  }
  write(true);
  result.result_dir = options.out;
  return result;
}

// The sigma flags are checked by InitialStddevOptions::Check (finite, >= 0), whose message names
// the value; CLI11's range check would print the bound as a 300-digit number.
void AddTrackerModelFlags(CLI::App* app, std::string* temporal, InitialStddevOptions* sigma) {
  app->add_option("--temporal", *temporal,
                  "Temporal model: root (constant velocity of the root translation, zero for the "
                  "rest), zero (velocity: the paper's) or constant (velocity of every DOF)")
      ->check(CLI::IsMember({"zero", "constant", "root"}))
      ->capture_default_str();
  app->add_option("--sigma-translation", sigma->translation,
                  "P_0: stddev of the root translation in the first layer [m]")
      ->capture_default_str();
  app->add_option("--sigma-root", sigma->root_rotation, "P_0: stddev of the root rotations [rad]")
      ->capture_default_str();
  app->add_option("--sigma-joint", sigma->joint_rotation,
                  "P_0: stddev of the other joints' rotations [rad] (each capped at a quarter of "
                  "its limit range)")
      ->capture_default_str();
}

namespace {

// The signal (SIGINT, SIGTERM) that asked `markerless track` to stop, or 0. A lock-free atomic
// store is all the handler does (async-signal-safe).
std::atomic<int> stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void RequestTrackStop(int signal) { stop_signal.store(signal); }

// Installs RequestTrackStop for SIGINT and SIGTERM while alive; restores the previous handlers.
class StopOnSignal {
 public:
  StopOnSignal()
      : previous_int_(std::signal(SIGINT, RequestTrackStop)),
        previous_term_(std::signal(SIGTERM, RequestTrackStop)) {
    stop_signal.store(0);
  }
  ~StopOnSignal() {
    std::signal(SIGINT, previous_int_);
    std::signal(SIGTERM, previous_term_);
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  void (*previous_int_)(int);
  void (*previous_term_)(int);
};

}  // namespace

int RunTrack(int argc, char** argv) {
  CLI::App app(
      "Track the body pose of every frame of a capture from its multi-view silhouettes with the\n"
      "annealed particle filter (Deutscher & Reid): per frame, M layers of N particles weighted\n"
      "by exp(-lambda E), E = silhouette mismatch + alpha * contour distance, averaged over the\n"
      "views. Writes RESULT/: result.json, body.glb, state.csv, joints.json/.csv (15 HumanEva\n"
      "joints, metres), motion.bvh, motion.asf/.amc and log.csv (energy, ESS and lambda per\n"
      "layer, time per frame). The same --seed gives identical results for any --threads.",
      "markerless track");
  TrackCommandOptions options;
  AnnealingOptions& annealing = options.annealing;
  app.add_option("capture", options.capture, "Capture folder (docs/CAPTURE_FORMAT.md)")->required();
  app.add_option("--out,-o", options.out, "Result folder")->required();
  app.add_flag("--overwrite", options.overwrite, "Replace an existing result folder");
  app.add_option("--body", options.body,
                 "Tracker body: a body file (.glb/.gltf from `markerless body`), or procedural | "
                 "cylinders | makehuman[:proxy741|male1591|female1605] built on the capture's "
                 "ground-truth skeleton (ground_truth/body.glb, else the ground-truth motion)")
      ->capture_default_str();
  app.add_option("--skeleton", options.skeleton,
                 "Skeleton for a built-in skin instead of the capture's: humanoid | S.asf | M.bvh");
  app.add_option("--makehuman-dir", options.makehuman_dir,
                 "MakeHuman assets for --body makehuman (default: <shared data>/makehuman)");
  app.add_option("--masks", options.masks,
                 "Silhouettes: auto (the capture's masks, else segmented from its background "
                 "frames), capture, segment, truth (ground-truth masks, for experiments)")
      ->check(CLI::IsMember({"auto", "capture", "segment", "truth"}))
      ->capture_default_str();
  app.add_option("--init", options.init,
                 "Initial pose: truth (fit to the ground-truth joints of the first frame), "
                 "standing (searched from the silhouettes), or a pose file (state.csv format or "
                 "JSON {\"dof\": value}); default truth when the capture has ground-truth joints");
  app.add_option("--frames", options.frames,
                 "Frames to track: A:B (inclusive, 0-based) or N (the first N); default all");
  app.add_option("--particles,-n", annealing.particles, "Particles per layer N")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--layers,-m", annealing.layers, "Annealing layers M")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--survival-rate", annealing.survival_rate,
                 "Survival rate alpha of every layer (ESS = alpha N), in (0, 1]")
      ->capture_default_str();
  std::string temporal = TemporalModelName(annealing.temporal);
  AddTrackerModelFlags(&app, &temporal, &options.sigma);
  std::string schedule = annealing.hierarchical ? "hierarchical" : "flat";
  app.add_option("--schedule", schedule,
                 "Annealing schedule: hierarchical (partitioned: root and torso in the first half "
                 "of the layers, then the limbs) or flat (every DOF in every layer); the same "
                 "evaluations")
      ->check(CLI::IsMember({"hierarchical", "flat"}))
      ->capture_default_str();
  app.add_option("--contour-weight", options.energy.contour_weight, "Weight alpha of the contour term")
      ->capture_default_str();
  app.add_option("--resolution", options.observation.tracking_size,
                 "Tracking resolution: longer image side [px] each camera is downsampled to "
                 "(integer factor)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--seed", annealing.seed, "Seed of every random draw")->capture_default_str();
  app.add_option("--threads", annealing.threads, "Worker threads (0: all cores); results identical")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--log-every", options.log_every,
                 "Log energy (and joint error vs ground truth) every K frames; 0: never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  bool quiet = false;
  app.add_flag("--quiet,-q", quiet, "No progress bar");
  app.footer(
      "Examples:\n"
      "  markerless track walk_capture --body procedural --out walk_result\n"
      "  markerless track walk_capture --body makehuman:proxy741 --particles 200 --layers 10 \\\n"
      "      --resolution 160 --frames 0:299 --seed 3 --out walk_mh --overwrite\n"
      "  markerless track real_capture --body subject.glb --init standing --out real_result");
  CLI11_PARSE(app, argc, argv);
  annealing.temporal = TemporalModelFromName(temporal);
  annealing.hierarchical = schedule == "hierarchical";
  options.command_line = "markerless track";
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    options.command_line +=
        argument.find_first_of(" \t\"'") == std::string::npos ? " " + argument : " '" + argument + "'";
  }

  // Ctrl-C (or SIGTERM) stops after the frame being tracked; the frames tracked so far are
  // written (result.json "complete": false) and the command fails naming the signal.
  const StopOnSignal stop_on_signal;
  std::unique_ptr<ProgressBar> bar;
  const TrackCommandResult result = RunTrackImpl(options, [&](const TrackProgress& p) {
    if (!bar) bar = std::make_unique<ProgressBar>("track", p.total, !quiet);
    bar->Update(p.done, fmt::format("frame {} E={:.4f}{}", p.frame, p.energy, p.lost ? " LOST" : ""));
    if (const int signal = stop_signal.load())
      MARKERLESS_THROW(Error, "interrupted by signal {} after frame {} ({} of {} frames tracked)",
                       signal, p.frame, p.done, p.total);
  });
  if (bar) bar->Finish();
  std::printf("%s\n", result.ToString().c_str());
  return 0;
}

}  // namespace markerless
