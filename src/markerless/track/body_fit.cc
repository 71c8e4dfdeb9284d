#include "markerless/track/body_fit.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/util/error.h"
#include "markerless/util/require.h"
#include "markerless/util/timer.h"

namespace markerless {

namespace {

// The ten unknowns as one vector. Arms and legs are searched as a length and a split, because
// a limb held nearly straight (walking) shows its length but hardly where its joint sits:
//   upper_arm = arm * arm_split,  forearm = arm / arm_split   (legs: thigh, shin alike).
enum Factor {
  kOverall, kTorso, kNeckHead, kShoulderWidth, kHipWidth, kArm, kArmSplit, kLeg, kLegSplit, kGirth,
  kNumFactors
};
using Factors = std::array<double, kNumFactors>;
constexpr std::array<const char*, kNumFactors> kFactorNames = {
    "overall", "torso", "neck_head", "shoulder_width", "hip_width", "arm", "arm_split", "leg",
    "leg_split", "girth"};

BodyProportions ProportionsOf(const Factors& f) {
  BodyProportions p;
  p.overall = f[kOverall];
  const auto set = [&](BodySegment s, double value) { p.segment[static_cast<int>(s)] = value; };
  set(BodySegment::kTorso, f[kTorso]);
  set(BodySegment::kNeckHead, f[kNeckHead]);
  set(BodySegment::kShoulderWidth, f[kShoulderWidth]);
  set(BodySegment::kHipWidth, f[kHipWidth]);
  set(BodySegment::kUpperArm, f[kArm] * f[kArmSplit]);
  set(BodySegment::kForearm, f[kArm] / f[kArmSplit]);
  set(BodySegment::kThigh, f[kLeg] * f[kLegSplit]);
  set(BodySegment::kShin, f[kLeg] / f[kLegSplit]);
  return p;
}

std::string FactorName(int i) { return kFactorNames[i]; }

// sigma_i of the proportions prior (body_fit.h), relative, per factor; 0: no prior (overall).
constexpr std::array<double, kNumFactors> kPriorSpread = {0.0,  0.06, 0.08, 0.07, 0.08,
                                                          0.05, 0.04, 0.05, 0.04, 0.15};

double ProportionsPrior(const Factors& f, double weight) {
  double sum = 0;
  for (int i = 0; i < kNumFactors; ++i)
    if (kPriorSpread[i] > 0) sum += std::pow(std::log(f[i]) / kPriorSpread[i], 2);
  return weight * sum;
}

// Stream frames of the fit's own draws (no tracked frame and no InitialiseAuto stream uses them).
int PoseStream(int level, int k) { return -100000 - 64 * (32 * level + k); }

// The state indices of the root's translation along the world (= the root's parent frame)
// axes x, y, z; -1 where the layout does not free it.
std::array<int, 3> RootTranslationDofs(const BodyModel& body) {
  std::array<int, 3> dofs = {-1, -1, -1};
  const Skeleton& skeleton = body.skeleton;
  for (int d = 0; d < body.layout.Size(); ++d) {
    const StateDof& dof = body.layout.dofs[d];
    if (dof.joint != 0) continue;
    const int channel = dof.frame_index - skeleton.ChannelOffset(0);
    const DofType type = skeleton.joint(0).channels[channel];
    if (!IsRotation(type)) dofs[static_cast<int>(DofAxis(type))] = d;
  }
  return dofs;
}

// A pose carried to a body of other proportions: the same joint angles, the root moved so that
// the lower ankle (along `up`) stays where it was -- a person standing on the floor keeps
// standing on it when a leg grows, which the pattern search's centimetre steps would not follow.
Eigen::VectorXd CarryPose(const BodyModel& body, const Skeleton& from, const Skeleton& to,
                          const EvalJointSet& eval, const std::array<int, 3>& root,
                          const Eigen::Vector3d& up, const Eigen::VectorXd& state) {
  if (root[0] < 0 || root[1] < 0 || root[2] < 0) return state;
  const Eigen::VectorXd frame = body.layout.FrameFromState(state);
  const auto ankle = [&](const Skeleton& skeleton) {
    JointTransforms world_from_joint;
    ComputeJointTransforms(skeleton, frame, &world_from_joint);
    const auto p = EvalJointPositions(eval, world_from_joint);
    const Eigen::Vector3d& left = p[static_cast<int>(EvalJoint::kLeftAnkle)];
    const Eigen::Vector3d& right = p[static_cast<int>(EvalJoint::kRightAnkle)];
    return std::pair{left, right};
  };
  const auto [from_left, from_right] = ankle(from);
  const auto [to_left, to_right] = ankle(to);
  const bool left_lower = up.dot(from_left) <= up.dot(from_right);
  const Eigen::Vector3d shift = left_lower ? from_left - to_left : from_right - to_right;
  Eigen::VectorXd carried = state;
  for (int a = 0; a < 3; ++a) {
    const StateDof& dof = body.layout.dofs[root[a]];
    carried[root[a]] = std::clamp(state[root[a]] + shift[a], dof.limits.lower, dof.limits.upper);
  }
  return carried;
}

struct FitState {
  Factors factors;
  std::vector<Eigen::VectorXd> poses;
  double energy = 0;  // F
};

}  // namespace

bool BodyFitOptions::Check(std::string* why) const {
  const auto fail = [why](std::string text) {
    if (why) *why = std::move(text);
    return false;
  };
  if (frames < 1 || frames > 32) return fail(fmt::format("fit frames {} is not in 1..32", frames));
  if (span_frames < 0) return fail(fmt::format("fit span {} frames is negative", span_frames));
  if (steps.empty()) return fail("no fit step sizes");
  for (const double step : steps)
    if (!(step > 0 && step < 0.5)) return fail(fmt::format("fit step {} is not in (0, 0.5)", step));
  if (sweeps < 1 || sweeps > 8) return fail(fmt::format("fit sweeps {} is not in 1..8", sweeps));
  if (!(min_gain >= 0)) return fail(fmt::format("fit min_gain {} is negative", min_gain));
  if (!(min_factor > 0 && min_factor <= 1 && max_factor >= 1 && std::isfinite(max_factor)))
    return fail(fmt::format("fit factor range [{}, {}] must contain 1 and be > 0", min_factor,
                            max_factor));
  if (!(min_overall > 0 && min_overall <= 1 && max_overall >= 1 && std::isfinite(max_overall)))
    return fail(fmt::format("fit overall range [{}, {}] must contain 1 and be > 0", min_overall,
                            max_overall));
  if (!(prior_weight >= 0 && std::isfinite(prior_weight)))
    return fail(fmt::format("fit prior weight {} is negative", prior_weight));
  if (pose_passes < 0 || pose_passes > 8)
    return fail(fmt::format("fit pose passes {} is not in 0..8", pose_passes));
  return start.Check(why);
}

BodyFitReport FitBody(const BodyModel& template_body, const FrameObserver& observe, int first_frame,
                      int last_frame, const Eigen::Vector3d& world_up,
                      const AnnealingOptions& annealing, const EnergyOptions& energy,
                      const BodyFitOptions& options) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  MARKERLESS_REQUIRE(last_frame >= first_frame, "fit-body: no frames to fit ({}..{})", first_frame,
                     last_frame);
  const Timer timer;
  BodyFitReport report;
  MeasureSkeleton(template_body.skeleton);  // names a missing evaluation joint, if any

  // Fit frames: `frames` frames spread evenly over [first, first + span], within the range.
  const int span = std::min(options.span_frames, last_frame - first_frame);
  const int wanted = std::min(options.frames, span + 1);
  std::vector<FrameObservations> observations;
  for (int k = 0; k < wanted; ++k) {
    const int frame =
        first_frame +
        (wanted == 1 ? 0 : static_cast<int>(std::lround(double(span) * k / (wanted - 1))));
    FrameObservations frame_observations;
    observe(frame, &frame_observations);
    // The first frame starts everything: name the cameras that see nobody there.
    if (k == 0) {
      std::vector<std::string> empty;
      for (const ViewObservation& view : frame_observations.views)
        if (!view.usable) empty.push_back(view.camera_name);
      MARKERLESS_REQUIRE(frame_observations.NumUsable() >= 2,
                         "fit-body: frame {} shows the person in {} camera(s) (empty masks: {}); "
                         "the fit needs at least 2 views of the first frame; start at another "
                         "frame (--frames) or check the masks",
                         frame, frame_observations.NumUsable(), fmt::join(empty, ", "));
      if (!empty.empty())
        spdlog::warn("fit-body: frame {}: empty masks in camera(s) {}; fitting from the other views",
                     frame, fmt::join(empty, ", "));
    }
    // A later frame seen by fewer than 2 cameras says little of the proportions: left out.
    if (k > 0 && frame_observations.NumUsable() < 2) {
      spdlog::warn("fit-body: frame {} is seen by {} camera(s); not fitted on", frame,
                   frame_observations.NumUsable());
      continue;
    }
    report.frames.push_back(frame);
    observations.push_back(std::move(frame_observations));
  }
  const int k_frames = static_cast<int>(report.frames.size());

  const auto make_filter = [&](const BodyModel& body) {
    return std::make_unique<AnnealedParticleFilter>(body, annealing, energy);
  };
  const auto clamp = [&](int i, double value) {
    const double low = i == kOverall ? options.min_overall : options.min_factor;
    const double high = i == kOverall ? options.max_overall : options.max_factor;
    return std::clamp(value, low, high);
  };
  // F at `factors` over the fit frames [0, frames_used), each pose refined from poses[k].
  // `poses` belong to the body of `poses_factors`; each is carried to the new body first.
  const EvalJointSet eval = MakeEvalJointSet(template_body.skeleton);
  const std::array<int, 3> root = RootTranslationDofs(template_body);
  const Eigen::Vector3d up = world_up.normalized();
  const auto evaluate = [&](const Factors& factors, const Factors& poses_factors,
                            const std::vector<Eigen::VectorXd>& poses, int frames_used,
                            int passes, int level) {
    FitState result;
    result.factors = factors;
    result.poses = poses;  // the frames beyond frames_used keep theirs
    const BodyModel body = ScaleBody(template_body, ProportionsOf(factors), factors[kGirth]);
    const Skeleton from = ScaleSkeleton(template_body.skeleton, ProportionsOf(poses_factors));
    const std::unique_ptr<AnnealedParticleFilter> filter = make_filter(body);
    double sum = 0;
    for (int k = 0; k < frames_used; ++k) {
      const Eigen::VectorXd carried =
          CarryPose(template_body, from, body.skeleton, eval, root, up, poses[k]);
      const PoseRefinement refined =
          filter->RefinePose(observations[k], carried, passes, 1.0, PoseStream(level, k));
      result.poses[k] = refined.state;
      report.evaluations += refined.evaluations;
      sum += refined.energy;
    }
    ++report.bodies_tried;
    result.energy = sum / frames_used + ProportionsPrior(factors, options.prior_weight);
    return result;
  };
  // Search directions in log-factor space: each factor alone, and two exchanges that keep what
  // the silhouettes pin down best -- the legs against the torso at constant stature (a longer
  // leg alone raises the head, so one factor at a time cannot slide along that valley), and the
  // shoulder width against the arms at constant arm span.
  const SkeletonMeasurements base = MeasureSkeleton(template_body.skeleton);
  const auto length = [&](BodySegment s) { return base.length_m[static_cast<int>(s)]; };
  std::vector<std::pair<std::string, Factors>> directions;
  for (int i = 0; i < kNumFactors; ++i) {
    Factors d{};
    d[i] = 1.0;
    directions.emplace_back(FactorName(i), d);
  }
  {
    Factors d{};
    d[kLeg] = 1.0;
    d[kTorso] = -(length(BodySegment::kThigh) + length(BodySegment::kShin)) / length(BodySegment::kTorso);
    directions.emplace_back("leg_vs_torso", d);
    Factors e{};
    e[kShoulderWidth] = 1.0;
    e[kArm] = -length(BodySegment::kShoulderWidth) /
              (2.0 * (length(BodySegment::kUpperArm) + length(BodySegment::kForearm)));
    directions.emplace_back("shoulders_vs_arms", e);
  }
  // The coordinate pattern search along `directions` (those touching `which`) at one step size.
  const auto pattern_search = [&](FitState* state, const std::vector<int>& which, double step,
                                  int frames_used) {
    for (int sweep = 0; sweep < options.sweeps; ++sweep) {
      bool changed = false;
      for (const auto& [name, direction] : directions) {
        const bool allowed = [&] {
          for (int i = 0; i < kNumFactors; ++i)
            if (direction[i] != 0 && std::find(which.begin(), which.end(), i) == which.end())
              return false;
          return true;
        }();
        if (!allowed) continue;
        for (const double sign : {1.0, -1.0}) {
          Factors trial = state->factors;
          for (int i = 0; i < kNumFactors; ++i)
            trial[i] = clamp(i, trial[i] * std::exp(sign * step * direction[i]));
          if (trial == state->factors) continue;
          FitState tried = evaluate(trial, state->factors, state->poses, frames_used, 0, 0);
          if (tried.energy < state->energy - options.min_gain) {
            spdlog::debug("fit-body: {} {:+.3f}: F {:.5f} -> {:.5f}", name, sign * step,
                          state->energy, tried.energy);
            *state = std::move(tried);
            changed = true;
            break;
          }
        }
      }
      if (!changed) break;
    }
  };

  // 1. The first pose, with the template.
  FitState state;
  state.factors.fill(1.0);
  {
    const std::unique_ptr<AnnealedParticleFilter> filter = make_filter(template_body);
    report.start = filter->InitialiseAuto(observations[0], world_up, options.start);
    report.evaluations += report.start.evaluations;
  }
  state.poses.assign(k_frames, report.start.state);
  state = evaluate(state.factors, state.factors, state.poses, 1, 0, 0);
  // 2. Every factor on that frame alone, the pose re-annealed after each step size.
  std::vector<int> all(kNumFactors);
  for (int i = 0; i < kNumFactors; ++i) all[i] = i;
  for (size_t level = 0; level < options.steps.size(); ++level) {
    pattern_search(&state, all, options.steps[level], 1);
    state = evaluate(state.factors, state.factors, state.poses, 1, options.pose_passes,
                     10 + static_cast<int>(level));
  }
  // The first pose searched again with that body (a search with the template's proportions
  // misplaces limbs that are too short or too long); kept when it fits better.
  {
    const BodyModel body = ScaleBody(template_body, ProportionsOf(state.factors), state.factors[kGirth]);
    const std::unique_ptr<AnnealedParticleFilter> filter = make_filter(body);
    const AutoStartReport again = filter->InitialiseAuto(observations[0], world_up, options.start);
    report.evaluations += again.evaluations;
    std::vector<Eigen::VectorXd> poses = state.poses;
    poses[0] = again.state;
    FitState searched = evaluate(state.factors, state.factors, poses, 1, 0, 0);
    spdlog::info("fit-body: frame {}: first pose searched again: F {:.4f} (was {:.4f})",
                 report.frames[0], searched.energy, state.energy);
    if (searched.energy < state.energy) {
      state = std::move(searched);
      for (size_t level = 0; level < options.steps.size(); ++level)
        pattern_search(&state, all, options.steps[level], 1);
    }
  }
  spdlog::info("fit-body: frame {}: overall scale {:.3f} (F {:.4f})", report.frames[0],
               state.factors[kOverall], state.energy);
  // 3. The other fit frames' poses, tracked with the body so far.
  if (k_frames > 1) {
    const BodyModel body = ScaleBody(template_body, ProportionsOf(state.factors), state.factors[kGirth]);
    const std::unique_ptr<AnnealedParticleFilter> filter = make_filter(body);
    filter->Initialise(state.poses[0]);
    FrameObservations frame_observations;
    int next = 1;
    for (int frame = first_frame + 1; frame <= report.frames.back(); ++frame) {
      const bool fit_frame = frame == report.frames[next];
      FrameObservations& current = fit_frame ? observations[next] : frame_observations;
      if (!fit_frame) observe(frame, &current);
      if (current.NumUsable() == 0) continue;  // (not a fit frame: those have >= 2 views)
      const FrameEstimate estimate = filter->Track(current, frame);
      report.evaluations += estimate.evaluations;
      if (fit_frame) state.poses[next++] = estimate.state;
    }
  }
  state = evaluate(state.factors, state.factors, state.poses, k_frames, options.pose_passes, 1);
  report.template_energy =
      evaluate(Factors{1, 1, 1, 1, 1, 1, 1, 1, 1, 1}, state.factors, state.poses, k_frames, 0, 0)
          .energy;
  // 4. Every factor on every fit frame, step by step, the poses re-annealed after each step.
  for (size_t level = 0; level < options.steps.size(); ++level) {
    pattern_search(&state, all, options.steps[level], k_frames);
    state = evaluate(state.factors, state.factors, state.poses, k_frames, options.pose_passes,
                     2 + static_cast<int>(level));
    spdlog::info("fit-body: step {:.3f}: energy {:.4f} over {} frames", options.steps[level],
                 state.energy, k_frames);
  }
  report.proportions = ProportionsOf(state.factors);
  report.girth = state.factors[kGirth];
  report.body = ScaleBody(template_body, report.proportions, report.girth);
  report.poses = state.poses;
  report.energy = state.energy;
  report.seconds = timer.ElapsedSeconds();
  return report;
}

}  // namespace markerless
