#include "markerless/io/joint_map_file.h"

#include <nlohmann/json.hpp>

#include <string>

#include "markerless/io/json_reader.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

JointNameMap ParseJointMap(std::string_view text, const std::filesystem::path& path) {
  const JsonReader reader(path, std::string(text));
  const nlohmann::json root = reader.Parse();
  if (!root.is_object())
    reader.Fail("", "a joint map is one JSON object {\"<H-Anim joint>\": \"<rig joint>\", ...}, "
                    "not " + JsonReader::Describe(root));
  if (root.empty()) reader.Fail("", "the joint map names no joint");
  JointNameMap map;
  for (const auto& [key, value] : root.items()) {
    const std::string rig_joint = reader.String(value, key);
    if (!IsCanonicalJointName(key))
      reader.Fail(key, "not a joint of the table (H-Anim names: humanoid_root, l_hip, l_knee, "
                       "l_ankle, vl1, vc7, skullbase, l_shoulder, l_elbow, l_wrist, ...; "
                       "body/joint_map.h)");
    if (rig_joint.empty()) reader.Fail(key, "names no rig joint (empty string)");
    map.emplace_back(key, rig_joint);
  }
  return map;
}

JointNameMap ReadJointMapFile(const std::filesystem::path& path) {
  return ParseJointMap(ReadFileToString(path), path);
}

}  // namespace markerless
