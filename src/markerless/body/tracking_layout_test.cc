#include "markerless/body/tracking_layout.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skeleton_convert.h"
#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<std::string> DofNames(const DofLayout& layout) {
  std::vector<std::string> names;
  for (const StateDof& dof : layout.dofs) names.push_back(dof.name);
  return names;
}

const StateDof& DofNamed(const DofLayout& layout, const std::string& name) {
  for (const StateDof& dof : layout.dofs)
    if (dof.name == name) return dof;
  throw std::runtime_error("no DOF " + name);
}

// A uniformly random state within the layout's limits (root translation within +-1 m, root
// rotation within +-pi).
Eigen::VectorXd RandomState(const DofLayout& layout, RandomStream* random, double shrink = 1.0) {
  Eigen::VectorXd state(layout.Size());
  for (int i = 0; i < layout.Size(); ++i) {
    const ChannelLimits& limits = layout.dofs[i].limits;
    const bool rotation = layout.dofs[i].name.find(".R") != std::string::npos;
    const double lower = std::isfinite(limits.lower) ? limits.lower : (rotation ? -M_PI : -1.0);
    const double upper = std::isfinite(limits.upper) ? limits.upper : (rotation ? M_PI : 1.0);
    const double mid = 0.5 * (lower + upper);
    state[i] = mid + shrink * (random->Uniform(lower, upper) - mid);
  }
  return state;
}

// The humanoid with its limits removed (so the layout's anatomical defaults apply).
Skeleton WithoutLimits(const Skeleton& skeleton) {
  Skeleton copy;
  for (Joint joint : skeleton.joints()) {
    joint.limits.assign(joint.channels.size(), ChannelLimits{});
    copy.AddJoint(joint);
  }
  return copy;
}

// The humanoid with its arms hanging (humerus frames turned by -+90 degrees about Z), then
// re-expressed with identity rest rotations and 3 rotation channels per joint (the BVH way).
Skeleton ArmsDownIdentityRest() {
  Skeleton arms_down;
  const Skeleton humanoid = MakeSampleHumanoid();
  for (Joint joint : humanoid.joints()) {
    if (joint.name == "lhumerus") joint.parent_from_joint_rest = AxisRotation(Axis::kZ, -M_PI / 2);
    if (joint.name == "rhumerus") joint.parent_from_joint_rest = AxisRotation(Axis::kZ, M_PI / 2);
    arms_down.AddJoint(joint);
  }
  Motion rest;
  rest.frames = arms_down.RestFrame().transpose();
  return WithoutLimits(ToIdentityRest(arms_down, rest).skeleton);
}

TEST(TrackingLayout, HumanoidHasThePapers25Dof) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const DofLayout layout = MakeTrackingLayout(humanoid);
  EXPECT_EQ(layout.Size(), 25);
  EXPECT_THAT(DofNames(layout),
              ::testing::ElementsAre(
                  "root.Tx", "root.Ty", "root.Tz", "root.Rx", "root.Ry", "root.Rz",
                  "lowerneck.Rx", "lowerneck.Ry", "lowerneck.Rz",
                  "lhumerus.Rx", "lhumerus.Ry", "lhumerus.Rz", "lradius.Ry",
                  "rhumerus.Rx", "rhumerus.Ry", "rhumerus.Rz", "rradius.Ry",
                  "lfemur.Rx", "lfemur.Ry", "lfemur.Rz", "ltibia.Rx",
                  "rfemur.Rx", "rfemur.Ry", "rfemur.Rz", "rtibia.Rx"));
  EXPECT_NO_THROW(layout.Validate(humanoid));
  EXPECT_EQ(layout.base_frame, humanoid.RestFrame());
  for (const StateDof& dof : layout.dofs) {
    EXPECT_EQ(humanoid.joint(dof.joint).name + "." +
                  DofTypeName(humanoid.joint(dof.joint).channels[dof.frame_index -
                                                                 humanoid.ChannelOffset(dof.joint)]),
              dof.name);
    // The humanoid bounds every channel but the root translation: its limits are used.
    const Joint& joint = humanoid.joint(dof.joint);
    EXPECT_EQ(dof.limits, joint.limits[dof.frame_index - humanoid.ChannelOffset(dof.joint)])
        << dof.name;
  }
  EXPECT_FALSE(DofNamed(layout, "root.Tx").limits.IsBounded());
}

TEST(TrackingLayout, OptionsAddTheirDof) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const std::set<std::string> base_names = [&] {
    const auto names = DofNames(MakeTrackingLayout(humanoid));
    return std::set<std::string>(names.begin(), names.end());
  }();
  struct Case {
    TrackingLayoutOptions options;
    std::set<std::string> added;
  };
  const std::vector<Case> cases = {
      {{.ankles = true}, {"lfoot.Rx", "lfoot.Rz", "rfoot.Rx", "rfoot.Rz"}},
      {{.wrists = true}, {"lwrist.Rx", "rwrist.Rx"}},
      {{.spine = true}, {"upperback.Rx", "upperback.Ry", "upperback.Rz"}},
  };
  for (const Case& c : cases) {
    const DofLayout layout = MakeTrackingLayout(humanoid, c.options);
    std::set<std::string> added;
    for (const std::string& name : DofNames(layout))
      if (!base_names.count(name)) added.insert(name);
    EXPECT_EQ(added, c.added);
    EXPECT_EQ(layout.Size(), 25 + static_cast<int>(c.added.size()));
  }
  const DofLayout all = MakeTrackingLayout(humanoid, {.ankles = true, .wrists = true, .spine = true});
  EXPECT_EQ(all.Size(), 34);
  EXPECT_NO_THROW(all.Validate(humanoid));
}

TEST(TrackingLayout, UsesAGivenBaseFrame) {
  const Skeleton humanoid = MakeSampleHumanoid();
  TrackingLayoutOptions options;
  options.base_frame = Eigen::VectorXd::Constant(humanoid.NumChannels(), 0.1);
  const DofLayout layout = MakeTrackingLayout(humanoid, options);
  EXPECT_EQ(layout.base_frame, options.base_frame);
  const Eigen::VectorXd frame = layout.FrameFromState(Eigen::VectorXd::Zero(layout.Size()));
  const int spine = humanoid.ChannelOffset(humanoid.JointIndex("upperback"));
  EXPECT_EQ(frame[spine], 0.1);
  EXPECT_EQ(frame[humanoid.ChannelOffset(humanoid.JointIndex("lfemur"))], 0.0);
  options.base_frame = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(MakeTrackingLayout(humanoid, options), InvalidInputError);
}

TEST(TrackingLayout, DefaultLimitsAreAnatomicalAndSided) {
  const Skeleton skeleton = WithoutLimits(MakeSampleHumanoid());
  const DofLayout layout = MakeTrackingLayout(skeleton, {.ankles = true, .wrists = true, .spine = true});
  for (const StateDof& dof : layout.dofs) {
    if (skeleton.joint(dof.joint).parent < 0) {
      EXPECT_FALSE(dof.limits.IsBounded()) << dof.name;
    } else {
      EXPECT_TRUE(std::isfinite(dof.limits.lower) && std::isfinite(dof.limits.upper)) << dof.name;
      EXPECT_LT(dof.limits.lower, dof.limits.upper) << dof.name;
    }
  }
  auto limits_deg = [&](const std::string& name) {
    const ChannelLimits l = DofNamed(layout, name).limits;
    return std::pair<double, double>(l.lower / kDeg, l.upper / kDeg);
  };
  auto expect_deg = [&](const std::string& name, double lower, double upper) {
    const auto [l, u] = limits_deg(name);
    EXPECT_NEAR(l, lower, 1e-9) << name;
    EXPECT_NEAR(u, upper, 1e-9) << name;
  };
  // Knees flex about +X (left): the same for both legs.
  expect_deg("ltibia.Rx", -10, 160);
  expect_deg("rtibia.Rx", -10, 160);
  // Elbows: flexion is about -Y for the left arm (along +X), +Y for the right (humanoid.cc).
  expect_deg("lradius.Ry", -160, 10);
  expect_deg("rradius.Ry", -10, 160);
  // Hips: flexion is negative about X on both sides; abduction (Z) mirrors.
  expect_deg("lfemur.Rx", -140, 30);
  expect_deg("rfemur.Rx", -140, 30);
  expect_deg("lfemur.Rz", -50, 70);
  expect_deg("rfemur.Rz", -70, 50);
  expect_deg("lowerneck.Rx", -45, 60);
  expect_deg("upperback.Rx", -30, 60);
}

TEST(TrackingLayout, KeepsOneSidedSkeletonBounds) {
  Skeleton skeleton;
  const Skeleton humanoid = MakeSampleHumanoid();
  for (Joint joint : humanoid.joints()) {
    if (joint.name == "ltibia") joint.limits = {{-0.05, std::numeric_limits<double>::infinity()}};
    skeleton.AddJoint(joint);
  }
  const DofLayout layout = MakeTrackingLayout(skeleton);
  EXPECT_EQ(DofNamed(layout, "ltibia.Rx").limits.lower, -0.05);
  EXPECT_NEAR(DofNamed(layout, "ltibia.Rx").limits.upper, 160 * kDeg, 1e-12);
}

// The limit sources: a skeleton bound narrower than the default (the sample humanoid's shoulder
// given ASF-like limits) is kept, widened to the default, or replaced by it; the root keeps the
// skeleton's. Names round-trip; other names are refused.
TEST(TrackingLayout, LimitSourcesKeepWidenOrReplaceTheSkeletonsLimits) {
  Skeleton skeleton;
  const Skeleton humanoid = MakeSampleHumanoid();
  for (Joint joint : humanoid.joints()) {
    if (joint.name == "lhumerus")
      for (ChannelLimits& limits : joint.limits) limits = {-60 * kDeg, 90 * kDeg};
    skeleton.AddJoint(joint);
  }
  const std::string dof = "lhumerus.Rx";
  const ChannelLimits fallback =
      DofNamed(MakeTrackingLayout(humanoid), dof).limits;  // the default (no skeleton limits)
  ASSERT_LT(fallback.lower, -60 * kDeg);
  ASSERT_GT(fallback.upper, 90 * kDeg);
  TrackingLayoutOptions options;
  const ChannelLimits own = DofNamed(MakeTrackingLayout(skeleton, options), dof).limits;
  EXPECT_DOUBLE_EQ(own.lower, -60 * kDeg);
  EXPECT_DOUBLE_EQ(own.upper, 90 * kDeg);
  for (const JointLimitSource source : {JointLimitSource::kWidest, JointLimitSource::kAnatomical}) {
    options.limits = source;
    const DofLayout layout = MakeTrackingLayout(skeleton, options);
    EXPECT_DOUBLE_EQ(DofNamed(layout, dof).limits.lower, fallback.lower)
        << JointLimitSourceName(source);
    EXPECT_DOUBLE_EQ(DofNamed(layout, dof).limits.upper, fallback.upper)
        << JointLimitSourceName(source);
    EXPECT_EQ(JointLimitSourceFromName(JointLimitSourceName(source)), source);
  }
  EXPECT_THROW(JointLimitSourceFromName("asf"), InvalidInputError);
}

// Setting a hinge DOF into its flexion range bends the limb the anatomical way.
void ExpectHingesBendForward(const Skeleton& skeleton, const DofLayout& layout) {
  const EvalJointSet eval = MakeEvalJointSet(skeleton);
  for (const std::string side : {"l_", "r_"}) {
    const int elbow = *FindJointByCanonicalName(skeleton, side + "elbow");
    const int knee = *FindJointByCanonicalName(skeleton, side + "knee");
    for (int hinge : {elbow, knee}) {
      int dof = -1;
      for (int i = 0; i < layout.Size(); ++i)
        if (layout.dofs[i].joint == hinge) {
          EXPECT_EQ(dof, -1) << "a hinge has one DOF";
          dof = i;
        }
      ASSERT_GE(dof, 0);
      Eigen::VectorXd state = Eigen::VectorXd::Zero(layout.Size());
      state[dof] = 80 * kDeg;  // within [-10, 160] flexion, mirrored or not
      if (layout.dofs[dof].limits.upper < 80 * kDeg) state[dof] = -80 * kDeg;
      EXPECT_NO_THROW(layout.CheckState(state)) << layout.dofs[dof].name;
      JointTransforms transforms;
      ComputeJointTransforms(skeleton, layout.FrameFromState(state), &transforms);
      const auto points = EvalJointPositions(eval, transforms);
      const bool is_elbow = hinge == elbow;
      const int proximal = static_cast<int>(
          is_elbow ? (side == "l_" ? EvalJoint::kLeftElbow : EvalJoint::kRightElbow)
                   : (side == "l_" ? EvalJoint::kLeftKnee : EvalJoint::kRightKnee));
      const double forward = points[proximal + 1].z() - points[proximal].z();  // wrist / ankle
      // The forearm swings forward (+Z), the shin backward.
      if (is_elbow) EXPECT_GT(forward, 0.15) << layout.dofs[dof].name;
      else EXPECT_LT(forward, -0.3) << layout.dofs[dof].name;
    }
  }
}

TEST(TrackingLayout, HingesBendTheAnatomicalWay) {
  const Skeleton humanoid = MakeSampleHumanoid();
  ExpectHingesBendForward(humanoid, MakeTrackingLayout(humanoid));
  const Skeleton no_limits = WithoutLimits(humanoid);
  ExpectHingesBendForward(no_limits, MakeTrackingLayout(no_limits));
}

TEST(TrackingLayout, PicksTheHingeChannelFromTheGeometry) {
  // T-pose, identity rest, 3 channels everywhere: the elbow hinge is about Y.
  Motion rest;
  rest.frames = MakeSampleHumanoid().RestFrame().transpose();
  const Skeleton t_pose = WithoutLimits(ToIdentityRest(MakeSampleHumanoid(), rest).skeleton);
  ASSERT_EQ(t_pose.joint(t_pose.JointIndex("lradius")).channels.size(), 3u);
  const DofLayout t_layout = MakeTrackingLayout(t_pose, {.ankles = true, .wrists = true});
  EXPECT_EQ(t_layout.Size(), 25 + 4 + 4);
  const auto t_names = DofNames(t_layout);
  for (const char* name : {"lradius.Ry", "rradius.Ry", "ltibia.Rx", "rtibia.Rx"})
    EXPECT_THAT(t_names, ::testing::Contains(name));
  // The forearm twist (about X in a T-pose) and the shin twist (Y) are left out.
  EXPECT_THAT(t_names, ::testing::Not(::testing::Contains("lwrist.Rx")));
  EXPECT_THAT(t_names, ::testing::Not(::testing::Contains("lfoot.Ry")));
  ExpectHingesBendForward(t_pose, t_layout);

  // Hanging arms: the elbow hinge is about X.
  const Skeleton arms_down = ArmsDownIdentityRest();
  const DofLayout d_layout = MakeTrackingLayout(arms_down, {.wrists = true});
  const auto d_names = DofNames(d_layout);
  for (const char* name : {"lradius.Rx", "rradius.Rx", "ltibia.Rx", "rtibia.Rx"})
    EXPECT_THAT(d_names, ::testing::Contains(name));
  EXPECT_THAT(d_names, ::testing::Not(::testing::Contains("lwrist.Ry")));
  ExpectHingesBendForward(arms_down, d_layout);
}

TEST(TrackingLayout, MissingJointsAreNamed) {
  Skeleton skeleton;
  const Skeleton humanoid = MakeSampleHumanoid();
  for (Joint joint : humanoid.joints()) {
    if (joint.name == "lowerneck") joint.name = "neck_base";
    skeleton.AddJoint(joint);
  }
  // Without vc7 the neck DOF fall back to vc4 (upperneck); without both, an error.
  EXPECT_EQ(MakeTrackingLayout(skeleton).dofs[6].name, "upperneck.Rx");
  Skeleton no_neck;
  for (Joint joint : skeleton.joints()) {
    if (joint.name == "upperneck") joint.name = "neck_middle";
    no_neck.AddJoint(joint);
  }
  try {
    MakeTrackingLayout(no_neck);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), ::testing::HasSubstr("vc7"));
    EXPECT_THAT(error.what(), ::testing::HasSubstr("lowerneck"));
  }
}

TEST(TrackingLayout, FrameFromSelectedStateKeepsFreeChannels) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const DofLayout layout = MakeTrackingLayout(humanoid, {.ankles = true});
  RandomStream random(3);
  Eigen::VectorXd frame(humanoid.NumChannels());
  for (int c = 0; c < frame.size(); ++c) frame[c] = random.Uniform(-1, 1);
  const Eigen::VectorXd round_trip = layout.FrameFromState(layout.SelectState(frame));
  std::vector<bool> free(frame.size(), false);
  for (const StateDof& dof : layout.dofs) free[dof.frame_index] = true;
  for (int c = 0; c < frame.size(); ++c)
    EXPECT_EQ(round_trip[c], free[c] ? frame[c] : layout.base_frame[c]) << c;
}

TEST(StateFit, StateFrameIsFittedExactly) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const DofLayout layout = MakeTrackingLayout(humanoid);
  const EvalJointSet eval = MakeEvalJointSet(humanoid);
  RandomStream random(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd state = RandomState(layout, &random);
    StateFitSummary summary;
    const Eigen::VectorXd fitted =
        FitStateToFrame(humanoid, layout, eval, layout.FrameFromState(state), {}, &summary);
    EXPECT_LT((fitted - state).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT(summary.final_max_error_m, 1e-12);
    EXPECT_EQ(summary.accepted_steps, 0);
  }
}

TEST(StateFit, ConvergesFromAPerturbedStart) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const DofLayout layout = MakeTrackingLayout(humanoid);
  const EvalJointSet eval = MakeEvalJointSet(humanoid);
  RandomStream random(9);
  JointTransforms transforms;
  for (int trial = 0; trial < 10; ++trial) {
    // A state inside the limits (away from them, so the optimum is interior), and a start
    // perturbed by ~0.15 rad / 5 cm.
    const Eigen::VectorXd truth = RandomState(layout, &random, 0.6);
    ComputeJointTransforms(humanoid, layout.FrameFromState(truth), &transforms);
    const auto target = EvalJointPositions(eval, transforms);
    Eigen::VectorXd start = truth;
    for (int i = 0; i < start.size(); ++i) start[i] += random.Normal(0.0, i < 3 ? 0.05 : 0.15);
    StateFitSummary summary;
    StateFitOptions options;
    options.max_iterations = 50;
    options.tolerance_m = 1e-12;
    const Eigen::VectorXd fitted =
        FitStateToPositions(humanoid, layout, eval, target, start, options, &summary);
    SCOPED_TRACE(summary.Report());
    EXPECT_GT(summary.initial_mean_error_m, 0.02);
    EXPECT_LT(summary.final_max_error_m, 1e-6);
    EXPECT_NO_THROW(layout.CheckState(fitted));
    // Joint positions fix the root translation and the hinge angles (limb lengths between
    // eval points; the shrunk range excludes the mirrored solution).
    for (const char* name : {"root.Tx", "root.Ty", "root.Tz", "lradius.Ry", "rradius.Ry",
                             "ltibia.Rx", "rtibia.Rx"}) {
      int i = 0;
      while (layout.dofs[i].name != name) ++i;
      EXPECT_NEAR(fitted[i], truth[i], 1e-5) << name;
    }
  }
}

TEST(StateFit, RefineReducesTheErrorOfAFullFrame) {
  // The built-in walk moves the spine and clavicles, which the 25 DOF layout does not free.
  const Skeleton humanoid = MakeSampleHumanoid();
  const DofLayout layout = MakeTrackingLayout(humanoid);
  const EvalJointSet eval = MakeEvalJointSet(humanoid);
  const Motion motion = MakeWalkMotion(humanoid);
  double copied_sum = 0.0, refined_sum = 0.0;
  for (int f = 0; f < motion.NumFrames(); f += 7) {
    StateFitSummary copied, refined;
    const Eigen::VectorXd frame = motion.Frame(f);
    const Eigen::VectorXd copy = FitStateToFrame(humanoid, layout, eval, frame, {.refine = false}, &copied);
    const Eigen::VectorXd fit = FitStateToFrame(humanoid, layout, eval, frame, {}, &refined);
    EXPECT_EQ(copied.iterations, 0);
    EXPECT_EQ(copy, layout.SelectState(frame));
    EXPECT_NEAR(refined.initial_rms_error_m, copied.final_rms_error_m, 1e-15);
    EXPECT_LE(refined.final_rms_error_m, copied.final_rms_error_m + 1e-15) << "frame " << f;
    EXPECT_NO_THROW(layout.CheckState(fit));
    // The summary's error is that of the returned state.
    JointTransforms a, b;
    ComputeJointTransforms(humanoid, layout.FrameFromState(fit), &a);
    ComputeJointTransforms(humanoid, frame, &b);
    EXPECT_NEAR(MeanEvalJointError(EvalJointPositions(eval, a), EvalJointPositions(eval, b)),
                refined.final_mean_error_m, 1e-12);
    copied_sum += copied.final_mean_error_m;
    refined_sum += refined.final_mean_error_m;
  }
  EXPECT_GT(copied_sum, 0.0);
  EXPECT_LT(refined_sum, 0.8 * copied_sum);
}

TEST(StateFit, RespectsLimits) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const DofLayout layout = MakeTrackingLayout(humanoid);
  const EvalJointSet eval = MakeEvalJointSet(humanoid);
  // A frame whose left knee is bent beyond its limit: the fit stays within limits.
  Eigen::VectorXd frame = humanoid.RestFrame();
  const int knee = *humanoid.FindChannel(humanoid.JointIndex("ltibia"), DofType::kRx);
  frame[knee] = 175 * kDeg;
  StateFitSummary summary;
  const Eigen::VectorXd fitted = FitStateToFrame(humanoid, layout, eval, frame, {}, &summary);
  EXPECT_NO_THROW(layout.CheckState(fitted));
  EXPECT_LE(summary.final_rms_error_m, summary.initial_rms_error_m);
}

TEST(StateFit, RejectsBadInput) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const DofLayout layout = MakeTrackingLayout(humanoid);
  const EvalJointSet eval = MakeEvalJointSet(humanoid);
  EXPECT_THROW(FitStateToFrame(humanoid, layout, eval, Eigen::VectorXd::Zero(4)), InvalidInputError);
  Eigen::VectorXd frame = humanoid.RestFrame();
  frame[5] = std::nan("");
  EXPECT_THROW(FitStateToFrame(humanoid, layout, eval, frame), InvalidInputError);
  StateFitOptions bad;
  bad.jacobian_step = 0.0;
  EXPECT_FALSE(bad.Check());
  EXPECT_THROW(FitStateToFrame(humanoid, layout, eval, humanoid.RestFrame(), bad), InvalidInputError);
  std::array<Eigen::Vector3d, kNumEvalJoints> target;
  target.fill(Eigen::Vector3d::Zero());
  EXPECT_THROW(FitStateToPositions(humanoid, layout, eval, target, Eigen::VectorXd::Zero(3)),
               InvalidInputError);
  target[4].x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(FitStateToPositions(humanoid, layout, eval, target,
                                   Eigen::VectorXd::Zero(layout.Size())),
               InvalidInputError);
}

// An EvalJointSet made for another (larger) skeleton used to be indexed unchecked.
TEST(StateFit, RejectsAnEvalJointSetOfAnotherSkeleton) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const DofLayout layout = MakeTrackingLayout(humanoid);
  EvalJointSet eval = MakeEvalJointSet(humanoid);
  eval.joint[kNumEvalJoints - 1] = humanoid.NumJoints();
  std::array<Eigen::Vector3d, kNumEvalJoints> target;
  target.fill(Eigen::Vector3d::Zero());
  EXPECT_THROW(FitStateToPositions(humanoid, layout, eval, target,
                                   Eigen::VectorXd::Zero(layout.Size())),
               InvalidInputError);
  EXPECT_THROW(FitStateToFrame(humanoid, layout, eval, humanoid.RestFrame()), InvalidInputError);
}

}  // namespace
}  // namespace markerless
