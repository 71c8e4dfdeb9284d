// A joint map file (`--joint-map FILE`): how the bones of a rig whose names follow no known
// convention (body/joint_map.h) play the table's joints. JSON, one object, canonical H-Anim
// name -> the rig's joint name, e.g.
//   {"humanoid_root": "pelvis", "l_hip": "thigh_L", "l_knee": "shin_L", "l_ankle": "foot_L",
//    "vl1": "spine_01", "vc7": "neck_01", "skullbase": "head", "l_shoulder": "upperarm_L",
//    "l_elbow": "lowerarm_L", "l_wrist": "hand_L", ...}
// Keys must be canonical names; values the rig's names (a 'prefix:' in front of the rig's may be
// left out). Which joints a body needs: at least the 15 evaluation joints' (joint_map.h).
#pragma once

#include <filesystem>
#include <string_view>

#include "markerless/body/joint_map.h"

namespace markerless {

// The pairs of a joint map text (`path` names it in errors). ParseError naming the file, line
// and key for malformed JSON, a value that is not a string, an empty object; InvalidInputError
// for a key that is not a canonical name.
JointNameMap ParseJointMap(std::string_view text, const std::filesystem::path& path);

// ParseJointMap of a file; IoError when it cannot be read.
JointNameMap ReadJointMapFile(const std::filesystem::path& path);

}  // namespace markerless
