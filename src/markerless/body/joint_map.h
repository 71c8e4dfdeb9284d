// Joint roles across skeleton naming conventions, and the HumanEva evaluation joints.
//
// A joint is the START of a bone, i.e. the point its rotation turns about (skeleton.h). Every
// convention below names joints that way, so one row of the table names the same anatomical joint
// in each. The canonical name of a row is its H-Anim (ISO/IEC 19774) joint name.
//
//   canonical (H-Anim)      CMU ASF    CMU BVH       MakeHuman cmu_mb   H-Anim alias
//   (a fifth column, Mixamo / Unity humanoid rigs: Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase,
//   Spine (vl5), Spine1 (vl1), Spine2 (vt6), Neck (vc7), Head, LeftShoulder (clavicle), LeftArm,
//   LeftForeArm, LeftHand, LeftHandMiddle1, LeftHandThumb1; no vc4 or midcarpal)
//   humanoid_root           root       Hips          Hips               HumanoidRoot
//   l_hip                   lfemur     LeftHip       LeftUpLeg
//   l_knee                  ltibia     LeftKnee      LeftLeg
//   l_ankle                 lfoot      LeftAnkle     LeftFoot           l_talocrural
//   l_metatarsal            ltoes      LeftToe       LeftToeBase        l_metatarsophalangeal_2
//   vl5                     lowerback  lowerback     LowerBack
//   vl1                     upperback  Chest         Spine
//   vt6                     thorax     Chest2        Spine1
//   vc7                     lowerneck  lowerneck     Neck
//   vc4                     upperneck  Neck          Neck1
//   skullbase               head       Head          Head
//   l_sternoclavicular      lclavicle  LeftCollar    LeftShoulder
//   l_shoulder              lhumerus   LeftShoulder  LeftArm
//   l_elbow                 lradius    LeftElbow     LeftForeArm
//   l_wrist                 lwrist     LeftWrist     LeftHand           l_radiocarpal
//   l_midcarpal_3           lhand      lhand         LeftFingerBase
//   l_metacarpophalangeal_3 lfingers   LFingers      LeftHandFinger1
//   l_carpometacarpal_1     lthumb     LThumb        LThumb
//   (and the r_ rows: rfemur/RightHip/RightUpLeg, ..., rthumb/RThumb/RThumb)
//
// The CMU pelvis bones (lhipjoint, LHipJoint; root to hip) have no H-Anim joint and no row.
// Names are case-sensitive; a joint also matches when its name ends in ':' or '|' + the table's
// name (exporters' namespaces and paths: "mixamorig:Hips", "Armature|Hips"). Note "LeftShoulder"
// is the clavicle in cmu_mb but the humerus in CMU BVH: a name is only mapped through the
// convention detected for the whole skeleton. H-Anim
// names are those of H-Anim 1.1 where the brief's canonical names come from (l_ankle, l_wrist);
// a skeleton may use the H-Anim 2.0 alias instead.
#pragma once

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "markerless/body/kinematics.h"
#include "markerless/body/skeleton.h"

namespace markerless {

enum class JointNaming { kCmuAsf, kCmuBvh, kMakeHumanCmu, kMixamo, kHAnim };

// "cmu_asf", "cmu_bvh", "makehuman_cmu", "mixamo", "hanim".
const char* JointNamingName(JointNaming naming);

// Which convention a skeleton's names follow: the column of the table that names the most of its
// joints, if it names at least 6 and strictly more than any other column; nullopt otherwise.
std::optional<JointNaming> DetectJointNaming(const Skeleton& skeleton);

// Index of the joint playing the role of the canonical H-Anim joint ("humanoid_root", "l_hip",
// "l_knee", "l_ankle", "l_shoulder", "l_elbow", "l_wrist", "skullbase", "vl5", ...; an H-Anim 2.0
// alias is accepted too), in the detected convention; nullopt if the name is unknown, the
// convention undetected or the joint absent.
std::optional<int> FindJointByCanonicalName(const Skeleton& skeleton, std::string_view hanim_name);

// The canonical (H-Anim) name of joint j, if the table knows it (in the detected convention).
std::optional<std::string> CanonicalJointName(const Skeleton& skeleton, int joint);

// The name a canonical joint has in a convention, e.g. ("l_shoulder", kCmuBvh) -> "LeftShoulder";
// nullopt for a name that is not in the table.
std::optional<std::string> ConventionJointName(std::string_view hanim_name, JointNaming naming);

// Whether a name is a canonical (H-Anim) name of the table (or its H-Anim 2.0 alias).
bool IsCanonicalJointName(std::string_view hanim_name);

// A joint map: (canonical H-Anim name, the rig's joint name) pairs, e.g. read from a user's
// --joint-map file (io/joint_map_file.h), for rigs whose names follow no known convention.
using JointNameMap = std::vector<std::pair<std::string, std::string>>;

// The skeleton with each mapped rig joint renamed to its canonical name (then detected as H-Anim;
// the other joints keep their names). InvalidInputError, naming map_name, for a name that is
// not canonical, a rig joint that does not exist (listing the rig's joints) or is mapped twice,
// or two joints that would share a name.
Skeleton RenameJointsToCanonical(const Skeleton& skeleton, const JointNameMap& map,
                                 const std::string& map_name);

// For a skeleton whose naming is not detected: a message for a person naming the closest
// convention, the main joints it lacks there, the skeleton's joints and how to write a joint map.
std::string JointNamingProblem(const Skeleton& skeleton);

// --- HumanEva evaluation joints ---------------------------------------------------------------

enum class EvalJoint {
  kPelvis, kThorax, kHead,
  kLeftShoulder, kLeftElbow, kLeftWrist, kRightShoulder, kRightElbow, kRightWrist,
  kLeftHip, kLeftKnee, kLeftAnkle, kRightHip, kRightKnee, kRightAnkle
};
constexpr int kNumEvalJoints = 15;

// "pelvis", "thorax", "head", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", ..., "r_ankle".
const char* EvalJointName(EvalJoint joint);

// Where each evaluation joint is, on any skeleton the table maps (canonical joints in brackets):
//   pelvis    origin of [humanoid_root] (CMU: the root, between the hips)
//   thorax    origin of [vc7], the base of the neck = the top of the thorax bone
//             ([vc4] on a skeleton without vc7). On CMU BVH (cgspeed) files lowerneck sits at the
//             origin of Chest2, so their thorax point lies lower than the ASF's by the thorax bone.
//   head      centre of the head = midpoint of the [skullbase] bone (its origin and its tip: the
//             end site, else the mean of its children's origins)
//   shoulder  origin of [l_shoulder] / [r_shoulder] (the humerus)
//   elbow     origin of [l_elbow] (the radius/forearm)
//   wrist     origin of [l_wrist] (the end of the forearm)
//   hip       origin of [l_hip] (the femur)
//   knee      origin of [l_knee] (the tibia)
//   ankle     origin of [l_ankle] (the foot)
// Each point is a joint index plus a fixed point in that joint's frame [m], computed once.
struct EvalJointSet {
  std::array<int, kNumEvalJoints> joint{};
  std::array<Eigen::Vector3d, kNumEvalJoints> point_in_joint{};
};

// Throws InvalidInputError naming the missing evaluation joint (and the canonical joint it needs).
EvalJointSet MakeEvalJointSet(const Skeleton& skeleton);

// point_in_world[i] = world_from_joint[joint[i]] * point_in_joint[i]   [m]
std::array<Eigen::Vector3d, kNumEvalJoints> EvalJointPositions(const EvalJointSet& set,
                                                               const JointTransforms& world_from_joint);

}  // namespace markerless
