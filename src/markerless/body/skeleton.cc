#include "markerless/body/skeleton.h"

#include <cmath>

#include "markerless/util/error.h"
#include "markerless/util/random.h"
#include "markerless/util/require.h"

namespace markerless {

const char* DofTypeName(DofType type) {
  static const char* kNames[] = {"Tx", "Ty", "Tz", "Rx", "Ry", "Rz"};
  return kNames[static_cast<int>(type)];
}

int Skeleton::AddJoint(Joint joint) {
  const int index = NumJoints();
  MARKERLESS_REQUIRE(!joint.name.empty(), "joint {} has an empty name", index);
  MARKERLESS_REQUIRE(index_by_name_.count(joint.name) == 0, "duplicate joint name '{}'", joint.name);
  if (index == 0) {
    MARKERLESS_REQUIRE(joint.parent == -1, "the first joint '{}' must be the root (parent -1)",
                     joint.name);
  } else {
    MARKERLESS_REQUIRE(joint.parent >= 0 && joint.parent < index,
                     "joint '{}' has parent index {}, which is not an earlier joint", joint.name,
                     joint.parent);
  }
  bool seen[6] = {false, false, false, false, false, false};
  for (DofType type : joint.channels) {
    MARKERLESS_REQUIRE(!seen[static_cast<int>(type)], "joint '{}' has channel {} twice", joint.name,
                     DofTypeName(type));
    seen[static_cast<int>(type)] = true;
  }
  if (joint.limits.empty()) joint.limits.resize(joint.channels.size());
  MARKERLESS_REQUIRE(joint.limits.size() == joint.channels.size(),
                   "joint '{}' has {} limits for {} channels", joint.name, joint.limits.size(),
                   joint.channels.size());
  MARKERLESS_REQUIRE(joint.offset_in_parent.allFinite(), "joint '{}' has a non-finite offset",
                   joint.name);
  MARKERLESS_REQUIRE(joint.parent_from_joint_rest.allFinite() &&
                       joint.parent_from_joint_rest.isUnitary(1e-6) &&
                       joint.parent_from_joint_rest.determinant() > 0,
                   "joint '{}' has a rest orientation that is not a rotation", joint.name);
  channel_offsets_.push_back(num_channels_);
  num_channels_ += static_cast<int>(joint.channels.size());
  index_by_name_.emplace(joint.name, index);
  joints_.push_back(std::move(joint));
  return index;
}

std::optional<int> Skeleton::FindJoint(std::string_view name) const {
  const auto it = index_by_name_.find(std::string(name));
  if (it == index_by_name_.end()) return std::nullopt;
  return it->second;
}

int Skeleton::JointIndex(std::string_view name) const {
  const std::optional<int> index = FindJoint(name);
  MARKERLESS_CHECK(index.has_value(), "the skeleton has no joint named '{}'", name);
  return *index;
}

std::vector<int> Skeleton::Children(int joint) const {
  std::vector<int> children;
  for (int j = joint + 1; j < NumJoints(); ++j)
    if (joints_[j].parent == joint) children.push_back(j);
  return children;
}

std::optional<int> Skeleton::FindChannel(int joint, DofType type) const {
  const std::vector<DofType>& channels = joints_[joint].channels;
  for (int c = 0; c < static_cast<int>(channels.size()); ++c)
    if (channels[c] == type) return channel_offsets_[joint] + c;
  return std::nullopt;
}

std::vector<Eigen::Vector3d> Skeleton::BoneTips(int joint) const {
  std::vector<Eigen::Vector3d> tips;
  for (int child : Children(joint)) tips.push_back(joints_[child].offset_in_parent);
  if (joints_[joint].end_site) tips.push_back(*joints_[joint].end_site);
  return tips;
}

void Skeleton::CheckFrame(const Eigen::Ref<const Eigen::VectorXd>& frame, double tolerance) const {
  MARKERLESS_CHECK(frame.size() == num_channels_, "a frame has {} values, the skeleton {} channels",
                   frame.size(), num_channels_);
  for (int j = 0; j < NumJoints(); ++j) {
    const Joint& joint = joints_[j];
    for (int c = 0; c < static_cast<int>(joint.channels.size()); ++c) {
      const double value = frame[channel_offsets_[j] + c];
      MARKERLESS_CHECK(std::isfinite(value), "joint '{}' channel {} is {}", joint.name,
                       DofTypeName(joint.channels[c]), value);
      const ChannelLimits& limits = joint.limits[c];
      MARKERLESS_CHECK(value >= limits.lower - tolerance && value <= limits.upper + tolerance,
                       "joint '{}' channel {} = {} is outside its limits [{}, {}]", joint.name,
                       DofTypeName(joint.channels[c]), value, limits.lower, limits.upper);
    }
  }
}

Eigen::Matrix3d JointMotionRotation(const Joint& joint, const double* values) {
  double angle_about[3] = {0.0, 0.0, 0.0};
  bool has_rotation = false;
  for (std::size_t c = 0; c < joint.channels.size(); ++c) {
    if (IsRotation(joint.channels[c])) {
      angle_about[static_cast<int>(DofAxis(joint.channels[c]))] = values[c];
      has_rotation = true;
    }
  }
  if (!has_rotation) return Eigen::Matrix3d::Identity();
  const auto& axes = joint.rotation_order.axes;
  return RotationFromEuler(
      {angle_about[static_cast<int>(axes[0])], angle_about[static_cast<int>(axes[1])],
       angle_about[static_cast<int>(axes[2])]},
      joint.rotation_order);
}

Eigen::Isometry3d ParentFromJoint(const Joint& joint, const double* values) {
  Eigen::Vector3d translation = joint.offset_in_parent;
  for (std::size_t c = 0; c < joint.channels.size(); ++c)
    if (!IsRotation(joint.channels[c]))
      translation[static_cast<int>(DofAxis(joint.channels[c]))] += values[c];
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  transform.linear() = joint.parent_from_joint_rest * JointMotionRotation(joint, values);
  transform.translation() = translation;
  return transform;
}

Eigen::VectorXd RandomFrameWithinLimits(const Skeleton& skeleton, RandomStream* random,
                                        double unbounded_range) {
  Eigen::VectorXd frame(skeleton.NumChannels());
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const Joint& joint = skeleton.joint(j);
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const ChannelLimits& limits = joint.limits[c];
      const double lower = std::isfinite(limits.lower) ? limits.lower : -unbounded_range;
      const double upper = std::isfinite(limits.upper) ? limits.upper : unbounded_range;
      frame[skeleton.ChannelOffset(j) + c] = random->Uniform(lower, upper);
    }
  }
  return frame;
}

}  // namespace markerless
