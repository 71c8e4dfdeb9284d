#include "markerless/body/tracking_layout.h"

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "markerless/body/kinematics.h"
#include "markerless/geometry/angles.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

// Anatomical default ranges [degrees] of the LEFT side's joints, as right-handed rotations about
// the body axes left (L), up (U) and forward (F) at the rest pose. The right side mirrors U and F
// ([lo, hi] -> [-hi, -lo]); a channel whose rest axis points against the body axis mirrors too.
enum class Role { kSpine, kNeck, kShoulder, kHip, kAnkle, kWrist };
struct RoleRanges {
  double range[3][2];  // about L, U, F
};
constexpr RoleRanges kDefaultRanges[] = {
    // spine [vl1]: +L bends the trunk forward (flexion 60, extension 30), twist 45, side bend 35
    {{{-30, 60}, {-45, 45}, {-35, 35}}},
    // neck [vc7]: +L tips the head forward (flexion 60, extension 45), turn 80, tilt 45
    {{{-45, 60}, {-80, 80}, {-45, 45}}},
    // shoulder: a ball joint with a large range; the bounds keep each Euler angle within a turn
    {{{-180, 180}, {-180, 180}, {-180, 180}}},
    // hip: -L flexes the thigh forward (flexion 140, extension 30), rotation 60, +F abducts the
    // left leg (abduction 70, adduction 50); generous, since Euler angles about fixed axes mix
    // rotation and abduction once the thigh is flexed
    {{{-140, 30}, {-60, 60}, {-50, 70}}},
    // ankle: +L points the toes down (plantarflexion 50, dorsiflexion 30), 30 about U, 35 about F
    {{{-30, 50}, {-30, 30}, {-35, 35}}},
    // wrist: flexion/extension and deviation within 90 degrees
    {{{-90, 90}, {-90, 90}, {-90, 90}}},
};
// Hinge flexion about the hinge axis (knee: left axis; elbow: upper_arm x forward), degrees:
// 10 of hyperextension, 160 of flexion.
constexpr double kHingeRange[2] = {-10, 160};

ChannelLimits Mirrored(ChannelLimits limits) { return {-limits.upper, -limits.lower}; }

struct BodyAxes {
  Eigen::Vector3d left, up, forward;  // unit, world, at the rest pose
};

std::string MissingJointMessage(const Skeleton& skeleton, std::string_view canonical) {
  const std::optional<JointNaming> naming = DetectJointNaming(skeleton);
  if (!naming) return fmt::format("joint '{}' (the skeleton's names follow no known convention)",
                                  canonical);
  return fmt::format("joint '{}' ('{}' in the {} convention)", canonical,
                     ConventionJointName(canonical, *naming).value_or("?"),
                     JointNamingName(*naming));
}

int RequireJoint(const Skeleton& skeleton, std::string_view canonical, std::string_view fallback = {}) {
  std::optional<int> joint = FindJointByCanonicalName(skeleton, canonical);
  if (!joint && !fallback.empty()) joint = FindJointByCanonicalName(skeleton, fallback);
  MARKERLESS_CHECK(joint.has_value(), "the tracking layout needs {}, which the skeleton lacks",
                   MissingJointMessage(skeleton, canonical));
  return *joint;
}

BodyAxes ComputeBodyAxes(const Skeleton& skeleton, const JointTransforms& rest) {
  const Eigen::Vector3d root = rest[RequireJoint(skeleton, "humanoid_root")].translation();
  const Eigen::Vector3d neck = rest[RequireJoint(skeleton, "vc7", "vc4")].translation();
  const Eigen::Vector3d l_hip = rest[RequireJoint(skeleton, "l_hip")].translation();
  const Eigen::Vector3d r_hip = rest[RequireJoint(skeleton, "r_hip")].translation();
  BodyAxes axes;
  MARKERLESS_CHECK((neck - root).norm() > 1e-9, "the skeleton's neck is at its root");
  axes.up = (neck - root).normalized();
  const Eigen::Vector3d across = l_hip - r_hip;
  axes.left = across - across.dot(axes.up) * axes.up;
  MARKERLESS_CHECK(axes.left.norm() > 1e-9, "the skeleton's hips are not apart across the body");
  axes.left.normalize();
  axes.forward = axes.left.cross(axes.up);
  return axes;
}

// Indices (within the joint) of its rotation channels.
std::vector<int> RotationChannels(const Skeleton& skeleton, int joint) {
  std::vector<int> channels;
  const Joint& j = skeleton.joint(joint);
  for (int c = 0; c < static_cast<int>(j.channels.size()); ++c)
    if (IsRotation(j.channels[c])) channels.push_back(c);
  MARKERLESS_CHECK(!channels.empty(), "the tracking layout needs rotation channels at joint '{}'",
                   j.name);
  return channels;
}

// The world axis of a rotation channel at the rest pose.
Eigen::Vector3d ChannelAxis(const Skeleton& skeleton, const JointTransforms& rest, int joint,
                            int channel) {
  const int axis = static_cast<int>(DofAxis(skeleton.joint(joint).channels[channel]));
  return rest[joint].linear().col(axis);
}

// The channel (of `channels`) whose rest axis is closest to `direction` (largest |cos|).
int ClosestChannel(const Skeleton& skeleton, const JointTransforms& rest, int joint,
                   const std::vector<int>& channels, const Eigen::Vector3d& direction) {
  int best = channels.front();
  double best_cos = -1.0;
  for (int c : channels) {
    const double cos = std::abs(ChannelAxis(skeleton, rest, joint, c).dot(direction));
    if (cos > best_cos) {
      best_cos = cos;
      best = c;
    }
  }
  return best;
}

// kSkeleton: the skeleton's limits where bounded, the default where not; kWidest: the wider of
// the two on each side; kAnatomical: the default.
ChannelLimits CombineLimits(const ChannelLimits& own, const ChannelLimits& fallback,
                            JointLimitSource source) {
  if (source == JointLimitSource::kAnatomical) return fallback;
  ChannelLimits limits{std::isfinite(own.lower) ? own.lower : fallback.lower,
                       std::isfinite(own.upper) ? own.upper : fallback.upper};
  if (source == JointLimitSource::kWidest) {
    limits.lower = std::min(limits.lower, fallback.lower);
    limits.upper = std::max(limits.upper, fallback.upper);
  }
  if (limits.lower > limits.upper) return own;  // a one-sided bound beyond the default range
  return limits;
}

class LayoutBuilder {
 public:
  LayoutBuilder(const Skeleton& skeleton, DofLayout* layout,
                JointLimitSource limits = JointLimitSource::kSkeleton)
      : skeleton_(skeleton), layout_(layout), limit_source_(limits) {
    ComputeJointTransforms(skeleton, skeleton.RestFrame(), &rest_);
    axes_ = ComputeBodyAxes(skeleton, rest_);
  }
  const JointTransforms& rest() const { return rest_; }
  const BodyAxes& axes() const { return axes_; }

  void Add(int joint, int channel, ChannelLimits limits) {
    StateDof dof;
    const Joint& j = skeleton_.joint(joint);
    dof.name = j.name + "." + DofTypeName(j.channels[channel]);
    dof.joint = joint;
    dof.frame_index = skeleton_.ChannelOffset(joint) + channel;
    dof.limits = limits;
    layout_->dofs.push_back(dof);
  }

  // Every channel of the root with the skeleton's own limits.
  void AddRoot(int joint) {
    const Joint& j = skeleton_.joint(joint);
    int translations = 0;
    for (int c = 0; c < static_cast<int>(j.channels.size()); ++c) {
      translations += IsRotation(j.channels[c]) ? 0 : 1;
      Add(joint, c, j.limits[c]);
    }
    MARKERLESS_CHECK(translations == 3 && j.channels.size() == 6,
                     "the tracking layout needs 3 translation and 3 rotation channels at the root "
                     "'{}', which has {} channels",
                     j.name, j.channels.size());
  }

  // Rotation channels with the role's default limits where the skeleton has none.
  void AddRotations(int joint, const std::vector<int>& channels, Role role, bool right_side) {
    const RoleRanges& ranges = kDefaultRanges[static_cast<int>(role)];
    for (int c : channels) {
      const Eigen::Vector3d axis = ChannelAxis(skeleton_, rest_, joint, c);
      const double cos[3] = {axis.dot(axes_.left), axis.dot(axes_.up), axis.dot(axes_.forward)};
      int k = 0;
      for (int i = 1; i < 3; ++i)
        if (std::abs(cos[i]) > std::abs(cos[k])) k = i;
      ChannelLimits fallback{ranges.range[k][0] * kDegree, ranges.range[k][1] * kDegree};
      if (right_side && k != 0) fallback = Mirrored(fallback);
      if (cos[k] < 0) fallback = Mirrored(fallback);
      Add(joint, c, CombineLimits(skeleton_.joint(joint).limits[c], fallback, limit_source_));
    }
  }

  // One hinge channel: the only rotation channel, or the one closest to hinge_axis.
  void AddHinge(int joint, const Eigen::Vector3d& hinge_axis) {
    const std::vector<int> channels = RotationChannels(skeleton_, joint);
    const int c = channels.size() == 1
                      ? channels.front()
                      : ClosestChannel(skeleton_, rest_, joint, channels, hinge_axis);
    ChannelLimits fallback{kHingeRange[0] * kDegree, kHingeRange[1] * kDegree};
    if (ChannelAxis(skeleton_, rest_, joint, c).dot(hinge_axis) < 0) fallback = Mirrored(fallback);
    Add(joint, c, CombineLimits(skeleton_.joint(joint).limits[c], fallback, limit_source_));
  }

  // All rotation channels but, when there are 3, the one closest to `twist_axis`.
  std::vector<int> AllButTwist(int joint, const Eigen::Vector3d& twist_axis) const {
    std::vector<int> channels = RotationChannels(skeleton_, joint);
    if (channels.size() == 3) {
      const int twist = ClosestChannel(skeleton_, rest_, joint, channels, twist_axis);
      channels.erase(std::find(channels.begin(), channels.end(), twist));
    }
    return channels;
  }

  Eigen::Vector3d RestDirection(int from, int to) const {
    const Eigen::Vector3d d = rest_[to].translation() - rest_[from].translation();
    MARKERLESS_CHECK(d.norm() > 1e-9, "joints '{}' and '{}' coincide at the rest pose",
                     skeleton_.joint(from).name, skeleton_.joint(to).name);
    return d.normalized();
  }

 private:
  const Skeleton& skeleton_;
  DofLayout* layout_;
  JointLimitSource limit_source_;
  JointTransforms rest_;
  BodyAxes axes_;
};

// The elbow's anatomical hinge axis (file comment, "Hinges").
Eigen::Vector3d ElbowHingeAxis(const LayoutBuilder& builder, int shoulder, int elbow) {
  const Eigen::Vector3d upper_arm = builder.RestDirection(shoulder, elbow);
  const Eigen::Vector3d hinge = upper_arm.cross(builder.axes().forward);
  // An upper arm along the forward axis: fall back to the up axis.
  return hinge.norm() > 1e-6 ? Eigen::Vector3d(hinge.normalized()) : builder.axes().up;
}

}  // namespace

std::vector<HingeAxis> AnatomicalHingeAxes(const Skeleton& skeleton) {
  DofLayout unused;
  const LayoutBuilder builder(skeleton, &unused);
  std::vector<HingeAxis> hinges;
  for (const char* side : {"l_", "r_"}) {
    const std::string p = side;
    const int shoulder = RequireJoint(skeleton, p + "shoulder");
    const int elbow = RequireJoint(skeleton, p + "elbow");
    hinges.push_back({elbow, ElbowHingeAxis(builder, shoulder, elbow)});
  }
  for (const char* side : {"l_", "r_"})
    hinges.push_back({RequireJoint(skeleton, std::string(side) + "knee"), builder.axes().left});
  return hinges;
}

SkeletonMotion AlignHingesForTracking(const Skeleton& skeleton, const Motion& motion,
                                      std::vector<std::string>* report) {
  std::vector<std::pair<int, double>> aligned;
  SkeletonMotion result = AlignHingeAxes(skeleton, motion, AnatomicalHingeAxes(skeleton), &aligned);
  if (report) {
    report->clear();
    for (const auto& [joint, angle] : aligned)
      report->push_back(fmt::format("{} (closest channel {:.1f} deg off the hinge)",
                                    skeleton.joint(joint).name, angle / kDegree));
  }
  return result;
}

const char* JointLimitSourceName(JointLimitSource source) {
  switch (source) {
    case JointLimitSource::kSkeleton:
      return "skeleton";
    case JointLimitSource::kWidest:
      return "widest";
    case JointLimitSource::kAnatomical:
      return "anatomical";
  }
  return "?";
}

JointLimitSource JointLimitSourceFromName(const std::string& name) {
  for (const JointLimitSource source :
       {JointLimitSource::kSkeleton, JointLimitSource::kWidest, JointLimitSource::kAnatomical})
    if (name == JointLimitSourceName(source)) return source;
  MARKERLESS_THROW(InvalidInputError, "joint limits '{}': expected skeleton, widest or anatomical",
                   name);
}

DofLayout MakeTrackingLayout(const Skeleton& skeleton, const TrackingLayoutOptions& options) {
  DofLayout layout;
  if (options.base_frame.size() == 0) {
    layout.base_frame = skeleton.RestFrame();
  } else {
    MARKERLESS_CHECK(options.base_frame.size() == skeleton.NumChannels(),
                     "the base frame has {} values, the skeleton {} channels",
                     options.base_frame.size(), skeleton.NumChannels());
    layout.base_frame = options.base_frame;
  }
  LayoutBuilder builder(skeleton, &layout, options.limits);

  builder.AddRoot(RequireJoint(skeleton, "humanoid_root"));
  if (options.spine) {
    const int spine = RequireJoint(skeleton, "vl1");
    builder.AddRotations(spine, RotationChannels(skeleton, spine), Role::kSpine, false);
  }
  const int neck = RequireJoint(skeleton, "vc7", "vc4");
  builder.AddRotations(neck, RotationChannels(skeleton, neck), Role::kNeck, false);

  for (int side = 0; side < 2; ++side) {
    const bool right = side == 1;
    const std::string p = right ? "r_" : "l_";
    const int shoulder = RequireJoint(skeleton, p + "shoulder");
    const int elbow = RequireJoint(skeleton, p + "elbow");
    builder.AddRotations(shoulder, RotationChannels(skeleton, shoulder), Role::kShoulder, right);
    builder.AddHinge(elbow, ElbowHingeAxis(builder, shoulder, elbow));
    if (options.wrists) {
      const int wrist = RequireJoint(skeleton, p + "wrist");
      builder.AddRotations(wrist, builder.AllButTwist(wrist, builder.RestDirection(elbow, wrist)),
                           Role::kWrist, right);
    }
  }
  for (int side = 0; side < 2; ++side) {
    const bool right = side == 1;
    const std::string p = right ? "r_" : "l_";
    const int hip = RequireJoint(skeleton, p + "hip");
    const int knee = RequireJoint(skeleton, p + "knee");
    builder.AddRotations(hip, RotationChannels(skeleton, hip), Role::kHip, right);
    builder.AddHinge(knee, builder.axes().left);
    if (options.ankles) {
      const int ankle = RequireJoint(skeleton, p + "ankle");
      builder.AddRotations(ankle, builder.AllButTwist(ankle, builder.RestDirection(knee, ankle)),
                           Role::kAnkle, right);
    }
  }
  layout.Validate(skeleton);
  return layout;
}

// --- Frame -> state ----------------------------------------------------------------------------

bool StateFitOptions::Check() const {
  return max_iterations >= 0 && std::isfinite(tolerance_m) && tolerance_m >= 0 &&
         std::isfinite(initial_damping) && initial_damping > 0 && std::isfinite(jacobian_step) &&
         jacobian_step > 0;
}

std::string StateFitSummary::Report() const {
  return fmt::format(
      "state fit: mean joint error {:.2f} -> {:.2f} mm (rms {:.2f} -> {:.2f}, max {:.2f} mm), "
      "{} iterations, {} accepted",
      initial_mean_error_m * 1e3, final_mean_error_m * 1e3, initial_rms_error_m * 1e3,
      final_rms_error_m * 1e3, final_max_error_m * 1e3, iterations, accepted_steps);
}

double MeanEvalJointError(const std::array<Eigen::Vector3d, kNumEvalJoints>& a,
                          const std::array<Eigen::Vector3d, kNumEvalJoints>& b) {
  double sum = 0.0;
  for (int i = 0; i < kNumEvalJoints; ++i) sum += (a[i] - b[i]).norm();
  return sum / kNumEvalJoints;
}

namespace {

constexpr int kNumResiduals = 3 * kNumEvalJoints;

// Evaluates r(x) = p(x) - target (stacked 15 x 3) with reused buffers.
class EvalJointResidual {
 public:
  EvalJointResidual(const Skeleton& skeleton, const DofLayout& layout,
                    const EvalJointSet& eval_joints,
                    const std::array<Eigen::Vector3d, kNumEvalJoints>& target)
      : skeleton_(skeleton), layout_(layout), eval_joints_(eval_joints), target_(target) {}

  void operator()(const Eigen::VectorXd& state, Eigen::VectorXd* residual) {
    layout_.FrameFromState(state, &frame_);
    ComputeJointTransforms(skeleton_, frame_, &world_from_joint_);
    const auto positions = EvalJointPositions(eval_joints_, world_from_joint_);
    residual->resize(kNumResiduals);
    for (int i = 0; i < kNumEvalJoints; ++i)
      residual->segment<3>(3 * i) = positions[i] - target_[i];
  }

 private:
  const Skeleton& skeleton_;
  const DofLayout& layout_;
  const EvalJointSet& eval_joints_;
  const std::array<Eigen::Vector3d, kNumEvalJoints>& target_;
  Eigen::VectorXd frame_;
  JointTransforms world_from_joint_;
};

void ErrorStats(const Eigen::VectorXd& residual, double* mean, double* rms, double* max) {
  double sum = 0.0;
  double worst = 0.0;
  for (int i = 0; i < kNumEvalJoints; ++i) {
    const double e = residual.segment<3>(3 * i).norm();
    sum += e;
    worst = std::max(worst, e);
  }
  if (mean) *mean = sum / kNumEvalJoints;
  if (rms) *rms = std::sqrt(residual.squaredNorm() / kNumEvalJoints);
  if (max) *max = worst;
}

// EvalJointPositions only asserts; a set made for another skeleton would index out of range.
void CheckEvalJointSet(const Skeleton& skeleton, const EvalJointSet& eval_joints) {
  for (int i = 0; i < kNumEvalJoints; ++i)
    MARKERLESS_CHECK(eval_joints.joint[i] >= 0 && eval_joints.joint[i] < skeleton.NumJoints() &&
                         eval_joints.point_in_joint[i].allFinite(),
                     "evaluation joint '{}' names joint {} of a {}-joint skeleton (an "
                     "EvalJointSet of another skeleton?)",
                     EvalJointName(static_cast<EvalJoint>(i)), eval_joints.joint[i],
                     skeleton.NumJoints());
}

void Clamp(const DofLayout& layout, Eigen::VectorXd* state) {
  for (int i = 0; i < layout.Size(); ++i)
    (*state)[i] = std::clamp((*state)[i], layout.dofs[i].limits.lower, layout.dofs[i].limits.upper);
}

}  // namespace

Eigen::VectorXd FitStateToPositions(const Skeleton& skeleton, const DofLayout& layout,
                                    const EvalJointSet& eval_joints,
                                    const std::array<Eigen::Vector3d, kNumEvalJoints>& target_in_world,
                                    const Eigen::Ref<const Eigen::VectorXd>& initial_state,
                                    const StateFitOptions& options, StateFitSummary* summary) {
  MARKERLESS_CHECK(options.Check(), "invalid state fit options");
  MARKERLESS_CHECK(initial_state.size() == layout.Size(),
                   "the initial state has {} values, the layout {} DOF", initial_state.size(),
                   layout.Size());
  MARKERLESS_CHECK(initial_state.allFinite(), "the initial state is not finite");
  for (int i = 0; i < kNumEvalJoints; ++i)
    MARKERLESS_CHECK(target_in_world[i].allFinite(), "target position of '{}' is not finite",
                     EvalJointName(static_cast<EvalJoint>(i)));
  layout.Validate(skeleton);
  CheckEvalJointSet(skeleton, eval_joints);
  MARKERLESS_CHECK(options.free_dofs.empty() ||
                       static_cast<int>(options.free_dofs.size()) == layout.Size(),
                   "free_dofs has {} entries, the layout {} DOF", options.free_dofs.size(),
                   layout.Size());

  const int n = layout.Size();
  EvalJointResidual residual_of(skeleton, layout, eval_joints, target_in_world);
  Eigen::VectorXd state = initial_state;
  Clamp(layout, &state);
  Eigen::VectorXd residual;
  residual_of(state, &residual);
  StateFitSummary local;
  ErrorStats(residual, &local.initial_mean_error_m, &local.initial_rms_error_m, nullptr);
  double cost = residual.squaredNorm();

  if (options.refine && n > 0) {
    Eigen::MatrixXd jacobian(kNumResiduals, n);
    Eigen::MatrixXd normal(n, n), system(n, n);
    Eigen::VectorXd rhs(n);
    Eigen::LDLT<Eigen::MatrixXd> solver(n);
    Eigen::VectorXd gradient(n), step(n), candidate(n), probe(n), residual_probe, residual_new;
    double damping = options.initial_damping;
    bool need_jacobian = true;
    for (int iteration = 0; iteration < options.max_iterations && cost > 0.0; ++iteration) {
      ++local.iterations;
      if (need_jacobian) {
        // Forward differences, stepping inward at an upper limit.
        for (int k = 0; k < n; ++k) {
          if (!options.free_dofs.empty() && !options.free_dofs[k]) {
            jacobian.col(k).setZero();
            continue;
          }
          probe = state;
          const double h = state[k] + options.jacobian_step > layout.dofs[k].limits.upper
                               ? -options.jacobian_step
                               : options.jacobian_step;
          probe[k] += h;
          residual_of(probe, &residual_probe);
          jacobian.col(k) = (residual_probe - residual) / h;
        }
        normal.noalias() = jacobian.transpose() * jacobian;
        gradient.noalias() = jacobian.transpose() * residual;
        need_jacobian = false;
      }
      // Damped normal equations (J^T J + lambda diag(J^T J)) step = -J^T r, with the DOFs held at
      // a limit (and pushed beyond it by the gradient) removed.
      system = normal;
      rhs = -gradient;
      for (int k = 0; k < n; ++k) {
        const ChannelLimits& limits = layout.dofs[k].limits;
        const bool held = (state[k] <= limits.lower && gradient[k] > 0) ||
                          (state[k] >= limits.upper && gradient[k] < 0) ||
                          (!options.free_dofs.empty() && !options.free_dofs[k]);
        if (held) {
          system.row(k).setZero();
          system.col(k).setZero();
          system(k, k) = 1.0;
          rhs[k] = 0.0;
        } else {
          system(k, k) += damping * std::max(normal(k, k), 1e-12);
        }
      }
      solver.compute(system);
      step = solver.solve(rhs);
      candidate = state + step;
      Clamp(layout, &candidate);
      residual_of(candidate, &residual_new);
      const double cost_new = residual_new.squaredNorm();
      if (std::isfinite(cost_new) && cost_new < cost) {
        const double rms_gain =
            std::sqrt(cost / kNumEvalJoints) - std::sqrt(cost_new / kNumEvalJoints);
        state = candidate;
        residual = residual_new;
        cost = cost_new;
        ++local.accepted_steps;
        damping = std::max(damping / 3.0, 1e-12);
        need_jacobian = true;
        if (rms_gain < options.tolerance_m) break;
      } else {
        damping *= 5.0;
        if (damping > 1e12) break;
      }
    }
  }
  ErrorStats(residual, &local.final_mean_error_m, &local.final_rms_error_m,
             &local.final_max_error_m);
  if (summary) *summary = local;
  return state;
}

Eigen::VectorXd FitStateToFrame(const Skeleton& skeleton, const DofLayout& layout,
                                const EvalJointSet& eval_joints,
                                const Eigen::Ref<const Eigen::VectorXd>& frame,
                                const StateFitOptions& options, StateFitSummary* summary) {
  MARKERLESS_CHECK(frame.size() == skeleton.NumChannels(),
                   "a frame has {} values, the skeleton {} channels", frame.size(),
                   skeleton.NumChannels());
  MARKERLESS_CHECK(frame.allFinite(), "the frame to fit is not finite");
  CheckEvalJointSet(skeleton, eval_joints);
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, frame, &world_from_joint);
  const std::array<Eigen::Vector3d, kNumEvalJoints> target =
      EvalJointPositions(eval_joints, world_from_joint);
  return FitStateToPositions(skeleton, layout, eval_joints, target, layout.SelectState(frame),
                             options, summary);
}

}  // namespace markerless
