// The tracking state (the paper's 25 DOF) on any skeleton the joint map knows, and the
// conversion of full frames to that state.
//
// Default layout, in this order (joints found with FindJointByCanonicalName):
//   root        [humanoid_root]  3 translations + 3 rotations (unbounded unless the skeleton bounds them)
//   neck        [vc7] (vc4 without vc7), the base of the neck, carrying neck and head: 3 rotations
//   shoulders   [l_shoulder], [r_shoulder]: 3 rotations each
//   elbows      [l_elbow], [r_elbow]: 1 hinge channel each
//   hips        [l_hip], [r_hip]: 3 rotations each
//   knees       [l_knee], [r_knee]: 1 hinge channel each
// Options add spine [vl1] 3 (after the root), wrists [l_wrist] 1 or 2 (after each elbow) and
// ankles [l_ankle] 2 (after each knee). A joint contributes its rotation channels in its own
// channel order; DOF names are "<joint>.<channel>" ("lfemur.Rx"). Every other channel keeps the
// layout's base_frame value (the rest pose unless a base frame is given).
//
// Hinges. A joint with one rotation channel (CMU ASF ltibia rx, lradius rx) uses it. Otherwise
// the channel whose axis, in world at the rest pose, is closest (|cos|) to the anatomical hinge
// axis is used:
//   knee   the body's left axis
//   elbow  a = normalise(upper_arm x forward) (upper_arm: shoulder -> elbow at rest), the hinge of
//          a palm-forward arm in a T-pose (a = up-ish) or hanging (a = left-ish); flexion is a
//          positive rotation about a.
// Body axes (world, from the rest pose): up = root -> base of neck; left = right hip -> left hip,
// made orthogonal to up; forward = left x up.
// On an identity-rest skeleton whose limb is oblique to the axes (MakeHuman's cmu_mb A-pose arms,
// hinge about 40 degrees from X) no channel is the hinge: the chosen one only approximates it
// (an elbow flexing about its axis: 19.9 mm mean, 251 mm worst joint error when copied, 18.8 mm
// after the fit, tracking_layout_cmu_test.cc). AlignHingesForTracking gives such joints a rest
// rotation that puts a channel on the axis (0 mm); bodies built to track with are aligned
// (BodySourceOptions::align_hinges). CMU's T-pose BVH hinges are within 0.4-3.4 degrees of a
// channel already.
// Two-of-three (ankles, wrists with 3 channels): the channel closest to the segment's long axis
// (shin for the ankle, forearm for the wrist) is the twist and is left out.
//
// Limits: the skeleton's channel limits where bounded (an ASF `limits` entry; a one-sided bound
// is completed by the default); otherwise an anatomical default (tracking_layout.cc), defined
// about the body axis nearest the channel's rest axis (hinges: about the hinge axis) and mirrored
// for the right side. Root channels get no default. Angles in radians, translations in metres.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "markerless/body/dof_layout.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/skeleton.h"
#include "markerless/body/skeleton_convert.h"

namespace markerless {

// Where the layout's joint limits come from (file comment, "Limits"). kSkeleton: the skeleton's
// own limits where bounded, the anatomical default elsewhere. kWidest: the wider of the two on
// each side: CMU's ASF limits are narrower than the subjects' own motions, e.g. the golf swing
// 64_01 holds a shoulder channel beyond its ASF limit in 85 % of its frames (by up to 50 degrees),
// the dance 05_02 in 36 % (up to 168), bending down 02_06 in 30 % (20). kAnatomical: the defaults
// alone. The root keeps the skeleton's limits in every case.
enum class JointLimitSource { kSkeleton, kWidest, kAnatomical };

// "skeleton" / "widest" / "anatomical", and back (InvalidInputError naming any other name).
const char* JointLimitSourceName(JointLimitSource source);
JointLimitSource JointLimitSourceFromName(const std::string& name);

struct TrackingLayoutOptions {
  bool ankles = false;         // + 2 DOF per ankle (flexion and inversion)
  bool wrists = false;         // + 1 DOF per wrist (CMU ASF lwrist) or 2 (3-channel wrists)
  bool spine = false;          // + 3 DOF at the mid-spine joint [vl1] (CMU upperback/Chest)
  Eigen::VectorXd base_frame{};  // values of the channels that are not free; empty: the rest pose
  JointLimitSource limits = JointLimitSource::kSkeleton;
};

// The anatomical flexion axes of the elbows and knees (world, at the rest pose) by which the
// layout picks the hinge channels (file comment, "Hinges"), in the order l_elbow, r_elbow,
// l_knee, r_knee. Throws InvalidInputError naming a missing joint.
std::vector<HingeAxis> AnatomicalHingeAxes(const Skeleton& skeleton);

// The skeleton and motion with the elbow and knee hinges aligned (AlignHingeAxes with
// AnatomicalHingeAxes): on an identity-rest skeleton with oblique limbs (a BVH A-pose, MakeHuman's
// cmu_mb rig) no rotation channel is the hinge, and the one the layout picks only approximates it;
// aligned, one channel turns about the anatomical axis exactly, and the layout picks it. Joint
// world positions are unchanged at every frame. `report` (optional): one line per joint changed.
// `motion` may have no frames (frames: 0 x skeleton.NumChannels()).
SkeletonMotion AlignHingesForTracking(const Skeleton& skeleton, const Motion& motion,
                                      std::vector<std::string>* report = nullptr);

// Throws InvalidInputError naming a joint that is missing or lacks the needed channels.
DofLayout MakeTrackingLayout(const Skeleton& skeleton, const TrackingLayoutOptions& options = {});

// Options of the frame -> state conversion.
struct StateFitOptions {
  bool refine = true;                   // false: only copy the free channels (clamped to limits)
  int max_iterations = 20;              // Levenberg-Marquardt iterations (accepted or not)
  double tolerance_m = 1e-7;            // stop when the RMS joint error improves less than this [m]
  double initial_damping = 1e-3;        // lambda, relative to the diagonal of J^T J
  double jacobian_step = 1e-6;          // forward-difference step [rad or m]
  std::vector<char> free_dofs{};        // empty: every DOF; else non-zero for the DOFs the fit
                                        // may change (one per layout DOF; the others stay)
  bool Check() const;                   // true when every field is finite and in range
};

// What a fit did. Errors: Euclidean distance per evaluation joint [m].
struct StateFitSummary {
  double initial_mean_error_m = 0.0;  // mean over the 15 joints at the start
  double initial_rms_error_m = 0.0;
  double final_mean_error_m = 0.0;
  double final_rms_error_m = 0.0;
  double final_max_error_m = 0.0;
  int iterations = 0;                 // LM iterations run
  int accepted_steps = 0;
  std::string Report() const;         // one line
};

// The state closest to a full frame: copy the free channels (clamped to the limits), then refine
// by Levenberg-Marquardt so that the 15 evaluation joints of layout.FrameFromState(state) best
// match those of `frame` (least squares sum_i |p_i(state) - p_i(frame)|^2, numeric Jacobian,
// steps projected onto the limits, a step kept only if it lowers the error).
Eigen::VectorXd FitStateToFrame(const Skeleton& skeleton, const DofLayout& layout,
                                const EvalJointSet& eval_joints,
                                const Eigen::Ref<const Eigen::VectorXd>& frame,
                                const StateFitOptions& options = {},
                                StateFitSummary* summary = nullptr);

// The same least-squares fit to given evaluation-joint positions [m, world], from initial_state
// (clamped to the limits); e.g. to fit the state to measured joint positions.
Eigen::VectorXd FitStateToPositions(const Skeleton& skeleton, const DofLayout& layout,
                                    const EvalJointSet& eval_joints,
                                    const std::array<Eigen::Vector3d, kNumEvalJoints>& target_in_world,
                                    const Eigen::Ref<const Eigen::VectorXd>& initial_state,
                                    const StateFitOptions& options = {},
                                    StateFitSummary* summary = nullptr);

// Mean over the 15 joints of |a_i - b_i| [m].
double MeanEvalJointError(const std::array<Eigen::Vector3d, kNumEvalJoints>& a,
                          const std::array<Eigen::Vector3d, kNumEvalJoints>& b);

}  // namespace markerless
