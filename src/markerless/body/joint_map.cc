#include "markerless/body/joint_map.h"

#include <fmt/format.h>

#include <array>
#include <cassert>
#include <vector>

#include "markerless/util/error.h"
#include "markerless/util/require.h"

namespace markerless {

namespace {

// One row per anatomical joint; see the table in the header. alias: an H-Anim 2.0 name or "".
struct JointNameRow {
  const char* hanim;
  const char* cmu_asf;
  const char* cmu_bvh;
  const char* makehuman_cmu;
  const char* mixamo;      // Mixamo / Unity humanoid rigs (often "mixamorig:" in front); "" = none
  const char* alias;
};

constexpr JointNameRow kJointNameTable[] = {
    {"humanoid_root", "root", "Hips", "Hips", "Hips", "HumanoidRoot"},
    {"l_hip", "lfemur", "LeftHip", "LeftUpLeg", "LeftUpLeg", ""},
    {"l_knee", "ltibia", "LeftKnee", "LeftLeg", "LeftLeg", ""},
    {"l_ankle", "lfoot", "LeftAnkle", "LeftFoot", "LeftFoot", "l_talocrural"},
    {"l_metatarsal", "ltoes", "LeftToe", "LeftToeBase", "LeftToeBase", "l_metatarsophalangeal_2"},
    {"r_hip", "rfemur", "RightHip", "RightUpLeg", "RightUpLeg", ""},
    {"r_knee", "rtibia", "RightKnee", "RightLeg", "RightLeg", ""},
    {"r_ankle", "rfoot", "RightAnkle", "RightFoot", "RightFoot", "r_talocrural"},
    {"r_metatarsal", "rtoes", "RightToe", "RightToeBase", "RightToeBase", "r_metatarsophalangeal_2"},
    {"vl5", "lowerback", "lowerback", "LowerBack", "Spine", ""},
    {"vl1", "upperback", "Chest", "Spine", "Spine1", ""},
    {"vt6", "thorax", "Chest2", "Spine1", "Spine2", ""},
    {"vc7", "lowerneck", "lowerneck", "Neck", "Neck", ""},
    {"vc4", "upperneck", "Neck", "Neck1", "", ""},
    {"skullbase", "head", "Head", "Head", "Head", ""},
    {"l_sternoclavicular", "lclavicle", "LeftCollar", "LeftShoulder", "LeftShoulder", ""},
    {"l_shoulder", "lhumerus", "LeftShoulder", "LeftArm", "LeftArm", ""},
    {"l_elbow", "lradius", "LeftElbow", "LeftForeArm", "LeftForeArm", ""},
    {"l_wrist", "lwrist", "LeftWrist", "LeftHand", "LeftHand", "l_radiocarpal"},
    {"l_midcarpal_3", "lhand", "lhand", "LeftFingerBase", "", ""},
    {"l_metacarpophalangeal_3", "lfingers", "LFingers", "LeftHandFinger1", "LeftHandMiddle1", ""},
    {"l_carpometacarpal_1", "lthumb", "LThumb", "LThumb", "LeftHandThumb1", ""},
    {"r_sternoclavicular", "rclavicle", "RightCollar", "RightShoulder", "RightShoulder", ""},
    {"r_shoulder", "rhumerus", "RightShoulder", "RightArm", "RightArm", ""},
    {"r_elbow", "rradius", "RightElbow", "RightForeArm", "RightForeArm", ""},
    {"r_wrist", "rwrist", "RightWrist", "RightHand", "RightHand", "r_radiocarpal"},
    {"r_midcarpal_3", "rhand", "rhand", "RightFingerBase", "", ""},
    {"r_metacarpophalangeal_3", "rfingers", "RFingers", "RightHandFinger1", "RightHandMiddle1", ""},
    {"r_carpometacarpal_1", "rthumb", "RThumb", "RThumb", "RightHandThumb1", ""},
};

constexpr int kMinNamesForDetection = 6;

const JointNameRow* FindRow(std::string_view hanim_name) {
  for (const JointNameRow& row : kJointNameTable)
    if (hanim_name == row.hanim || (row.alias[0] != '\0' && hanim_name == row.alias)) return &row;
  return nullptr;
}

// The joint called `name`, or else the one whose name ends in ":" + name or "|" + name (a
// namespace or a path in front, as exporters write them: "mixamorig:Hips", "Armature|Hips").
std::optional<int> FindJointNamed(const Skeleton& skeleton, std::string_view name) {
  if (name.empty()) return std::nullopt;
  if (std::optional<int> joint = skeleton.FindJoint(name)) return joint;
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const std::string& full = skeleton.joint(j).name;
    if (full.size() > name.size() &&
        full.compare(full.size() - name.size(), name.size(), name) == 0) {
      const char before = full[full.size() - name.size() - 1];
      if (before == ':' || before == '|') return j;
    }
  }
  return std::nullopt;
}

// The joint of a row in a skeleton following `naming` (tries the alias for H-Anim).
std::optional<int> FindRowJoint(const Skeleton& skeleton, const JointNameRow& row,
                                JointNaming naming) {
  switch (naming) {
    case JointNaming::kCmuAsf: return FindJointNamed(skeleton, row.cmu_asf);
    case JointNaming::kCmuBvh: return FindJointNamed(skeleton, row.cmu_bvh);
    case JointNaming::kMakeHumanCmu: return FindJointNamed(skeleton, row.makehuman_cmu);
    case JointNaming::kMixamo: return FindJointNamed(skeleton, row.mixamo);
    case JointNaming::kHAnim:
      if (std::optional<int> joint = FindJointNamed(skeleton, row.hanim)) return joint;
      return FindJointNamed(skeleton, row.alias);
  }
  return std::nullopt;
}

constexpr JointNaming kAllNamings[] = {JointNaming::kCmuAsf, JointNaming::kCmuBvh,
                                       JointNaming::kMakeHumanCmu, JointNaming::kMixamo,
                                       JointNaming::kHAnim};

// How many rows of the table a convention finds in the skeleton.
int CountNamedJoints(const Skeleton& skeleton, JointNaming naming) {
  int count = 0;
  for (const JointNameRow& row : kJointNameTable)
    if (FindRowJoint(skeleton, row, naming)) ++count;
  return count;
}

// The skeleton's joint names, comma-separated, at most `limit` of them.
std::string JointNameList(const Skeleton& skeleton, int limit = 60) {
  std::string names;
  for (int j = 0; j < skeleton.NumJoints() && j < limit; ++j)
    names += (j ? ", " : "") + skeleton.joint(j).name;
  if (skeleton.NumJoints() > limit) names += ", ...";
  return names;
}

}  // namespace

const char* JointNamingName(JointNaming naming) {
  switch (naming) {
    case JointNaming::kCmuAsf: return "cmu_asf";
    case JointNaming::kCmuBvh: return "cmu_bvh";
    case JointNaming::kMakeHumanCmu: return "makehuman_cmu";
    case JointNaming::kMixamo: return "mixamo";
    case JointNaming::kHAnim: return "hanim";
  }
  return "unknown";
}

std::optional<JointNaming> DetectJointNaming(const Skeleton& skeleton) {
  int best_count = 0;
  int second_count = 0;
  std::optional<JointNaming> best;
  for (JointNaming naming : kAllNamings) {
    const int count = CountNamedJoints(skeleton, naming);
    if (count > best_count) {
      second_count = best_count;
      best_count = count;
      best = naming;
    } else if (count > second_count) {
      second_count = count;
    }
  }
  if (best_count < kMinNamesForDetection || best_count == second_count) return std::nullopt;
  return best;
}

std::optional<int> FindJointByCanonicalName(const Skeleton& skeleton, std::string_view hanim_name) {
  const JointNameRow* row = FindRow(hanim_name);
  if (row == nullptr) return std::nullopt;
  const std::optional<JointNaming> naming = DetectJointNaming(skeleton);
  if (!naming) return std::nullopt;
  return FindRowJoint(skeleton, *row, *naming);
}

std::optional<std::string> CanonicalJointName(const Skeleton& skeleton, int joint) {
  MARKERLESS_CHECK(joint >= 0 && joint < skeleton.NumJoints(),
                   "joint index {} is not in a {}-joint skeleton", joint, skeleton.NumJoints());
  const std::optional<JointNaming> naming = DetectJointNaming(skeleton);
  if (!naming) return std::nullopt;
  for (const JointNameRow& row : kJointNameTable)
    if (FindRowJoint(skeleton, row, *naming) == joint) return std::string(row.hanim);
  return std::nullopt;
}

std::optional<std::string> ConventionJointName(std::string_view hanim_name, JointNaming naming) {
  const JointNameRow* row = FindRow(hanim_name);
  if (row == nullptr) return std::nullopt;
  switch (naming) {
    case JointNaming::kCmuAsf: return std::string(row->cmu_asf);
    case JointNaming::kCmuBvh: return std::string(row->cmu_bvh);
    case JointNaming::kMakeHumanCmu: return std::string(row->makehuman_cmu);
    case JointNaming::kMixamo:
      if (row->mixamo[0] == '\0') return std::nullopt;
      return std::string(row->mixamo);
    case JointNaming::kHAnim: return std::string(row->hanim);
  }
  return std::nullopt;
}

bool IsCanonicalJointName(std::string_view hanim_name) { return FindRow(hanim_name) != nullptr; }

Skeleton RenameJointsToCanonical(const Skeleton& skeleton, const JointNameMap& map,
                                 const std::string& map_name) {
  std::vector<std::string> names(skeleton.NumJoints());
  for (int j = 0; j < skeleton.NumJoints(); ++j) names[j] = skeleton.joint(j).name;
  for (const auto& [canonical, rig_joint] : map) {
    MARKERLESS_REQUIRE(IsCanonicalJointName(canonical),
                       "{}: '{}' is not a joint name of the table (H-Anim names such as "
                       "humanoid_root, l_hip, l_knee, l_ankle, vl1, vc7, skullbase, l_shoulder, "
                       "l_elbow, l_wrist; body/joint_map.h)",
                       map_name, canonical);
    const std::optional<int> joint = FindJointNamed(skeleton, rig_joint);
    MARKERLESS_REQUIRE(joint.has_value(), "{}: the rig has no joint '{}' (for {}); its joints: {}",
                       map_name, rig_joint, canonical, JointNameList(skeleton));
    MARKERLESS_REQUIRE(names[*joint] == skeleton.joint(*joint).name,
                       "{}: rig joint '{}' is mapped twice ({} and {})", map_name, rig_joint,
                       names[*joint], canonical);
    names[*joint] = canonical;
  }
  Skeleton renamed;
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    Joint joint = skeleton.joint(j);
    joint.name = names[j];
    for (int k = 0; k < j; ++k)
      MARKERLESS_REQUIRE(names[k] != names[j], "{}: two joints would be called '{}'", map_name,
                         names[j]);
    renamed.AddJoint(std::move(joint));
  }
  return renamed;
}

std::string JointNamingProblem(const Skeleton& skeleton) {
  // The convention that names the most, and which of the joints a body needs it lacks.
  constexpr std::array<const char*, 13> kNeeded = {
      "humanoid_root", "l_hip",      "l_knee",  "l_ankle", "r_hip",      "r_knee",  "r_ankle",
      "skullbase",     "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow"};
  JointNaming best = JointNaming::kHAnim;
  int best_count = -1;
  for (JointNaming naming : kAllNamings) {
    const int count = CountNamedJoints(skeleton, naming);
    if (count > best_count) {
      best_count = count;
      best = naming;
    }
  }
  std::string missing;
  for (const char* name : kNeeded)
    if (!FindRowJoint(skeleton, *FindRow(name), best))
      missing += fmt::format("{}{} ({})", missing.empty() ? "" : ", ", name,
                             ConventionJointName(name, best).value_or("no name there"));
  return fmt::format(
      "its joint names follow none of the known conventions (CMU ASF, CMU BVH, MakeHuman, "
      "Mixamo, H-Anim; a prefix such as 'mixamorig:' is ignored): the closest, {}, names {} of "
      "the table's joints and lacks {}. Its joints: {}. For a rigged mesh skin, write a joint map, a "
      "JSON file {{\"humanoid_root\": \"<your pelvis bone>\", \"l_hip\": \"<left thigh bone>\", "
      "...}} naming at least the joints above (H-Anim names; body/joint_map.h lists them), and "
      "pass --joint-map FILE; a skeleton file needs the names of one of those conventions",
      JointNamingName(best), best_count, missing.empty() ? "none of the main ones" : missing,
      JointNameList(skeleton));
}

// --- HumanEva evaluation joints ---------------------------------------------------------------

namespace {

struct EvalJointRow {
  const char* name;       // EvalJointName
  const char* canonical;  // the joint whose frame holds the point
  const char* fallback;   // tried when `canonical` is absent, or nullptr
  bool bone_midpoint;     // the midpoint of the joint's bone instead of its origin
};

// In EvalJoint order.
constexpr EvalJointRow kEvalJointTable[kNumEvalJoints] = {
    {"pelvis", "humanoid_root", nullptr, false},
    {"thorax", "vc7", "vc4", false},
    {"head", "skullbase", nullptr, true},
    {"l_shoulder", "l_shoulder", nullptr, false},
    {"l_elbow", "l_elbow", nullptr, false},
    {"l_wrist", "l_wrist", nullptr, false},
    {"r_shoulder", "r_shoulder", nullptr, false},
    {"r_elbow", "r_elbow", nullptr, false},
    {"r_wrist", "r_wrist", nullptr, false},
    {"l_hip", "l_hip", nullptr, false},
    {"l_knee", "l_knee", nullptr, false},
    {"l_ankle", "l_ankle", nullptr, false},
    {"r_hip", "r_hip", nullptr, false},
    {"r_knee", "r_knee", nullptr, false},
    {"r_ankle", "r_ankle", nullptr, false},
};

}  // namespace

const char* EvalJointName(EvalJoint joint) {
  const int index = static_cast<int>(joint);
  if (index < 0 || index >= kNumEvalJoints) return "unknown";
  return kEvalJointTable[index].name;
}

EvalJointSet MakeEvalJointSet(const Skeleton& skeleton) {
  const std::optional<JointNaming> naming = DetectJointNaming(skeleton);
  MARKERLESS_REQUIRE(naming.has_value(), "the skeleton's evaluation joints cannot be found: {}",
                     JointNamingProblem(skeleton));
  EvalJointSet set;
  for (int i = 0; i < kNumEvalJoints; ++i) {
    const EvalJointRow& row = kEvalJointTable[i];
    std::optional<int> joint = FindJointByCanonicalName(skeleton, row.canonical);
    if (!joint && row.fallback) joint = FindJointByCanonicalName(skeleton, row.fallback);
    MARKERLESS_REQUIRE(joint.has_value(),
                     "the skeleton has no joint for evaluation joint '{}' (needs '{}' = '{}' in "
                     "the {} convention)",
                     row.name, row.canonical,
                     ConventionJointName(row.canonical, *naming).value_or("?"),
                     JointNamingName(*naming));
    set.joint[i] = *joint;
    set.point_in_joint[i] = Eigen::Vector3d::Zero();
    if (row.bone_midpoint) {
      // Tip of the bone: its end site, else the mean of its children's origins.
      const Joint& bone = skeleton.joint(*joint);
      Eigen::Vector3d tip = Eigen::Vector3d::Zero();
      if (bone.end_site) {
        tip = *bone.end_site;
      } else {
        const std::vector<int> children = skeleton.Children(*joint);
        MARKERLESS_CHECK(!children.empty(),
                         "evaluation joint '{}' is the midpoint of bone '{}', which has neither "
                         "an end site nor children",
                         row.name, bone.name);
        for (int child : children) tip += skeleton.joint(child).offset_in_parent;
        tip /= static_cast<double>(children.size());
      }
      set.point_in_joint[i] = 0.5 * tip;
    }
  }
  return set;
}

std::array<Eigen::Vector3d, kNumEvalJoints> EvalJointPositions(
    const EvalJointSet& set, const JointTransforms& world_from_joint) {
  std::array<Eigen::Vector3d, kNumEvalJoints> point_in_world;
  for (int i = 0; i < kNumEvalJoints; ++i) {
    assert(set.joint[i] >= 0 && set.joint[i] < static_cast<int>(world_from_joint.size()));
    point_in_world[i] = world_from_joint[set.joint[i]] * set.point_in_joint[i];
  }
  return point_in_world;
}

}  // namespace markerless
