// The skeleton model and motions.
//
// A Skeleton is a tree of joints stored parents-before-children (Pinocchio's "model"). Each joint
// has a frame; its pose relative to the parent frame, for channel values q, is
//
//   parent_from_joint(q) = Translation(offset_in_parent + t(q)) * parent_from_joint_rest * R(q)
//
// where t(q) = (Tx, Ty, Tz) channel values (0 where absent), expressed in the parent frame, and
//   R(q) = R_{o0}(r_{o0}) * R_{o1}(r_{o1}) * R_{o2}(r_{o2})
// with (o0, o1, o2) = rotation_order.axes and r_a the joint's rotation channel value about axis a
// (0 where the joint has no such channel). So rotation_order fixes how the rotation channels
// compose, independently of the order in which the channels are stored (channels) in a file.
// The root's parent frame is the skeleton's world frame (the file's axes: CMU data is Y-up).
//
// Units: metres and radians everywhere; readers convert file units.
// A frame of a motion is one value per channel, joints in index order, each joint's channels in
// its `channels` order (the layout of an AMC/BVH frame line).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "markerless/geometry/rotation.h"

namespace markerless {

enum class DofType : unsigned char { kTx, kTy, kTz, kRx, kRy, kRz };

inline bool IsRotation(DofType type) { return type >= DofType::kRx; }
// The axis a channel translates along or rotates about.
inline Axis DofAxis(DofType type) { return static_cast<Axis>(static_cast<int>(type) % 3); }
// "Tx", "Ty", "Tz", "Rx", "Ry", "Rz".
const char* DofTypeName(DofType type);

// Closed interval of allowed channel values (radians or metres).
struct ChannelLimits {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool IsBounded() const {
    return lower > -std::numeric_limits<double>::infinity() ||
           upper < std::numeric_limits<double>::infinity();
  }
  bool operator==(const ChannelLimits&) const = default;
};

struct Joint {
  std::string name;
  int parent = -1;  // index of the parent joint; -1 for the root
  Eigen::Vector3d offset_in_parent = Eigen::Vector3d::Zero();  // [m], in the parent frame
  Eigen::Matrix3d parent_from_joint_rest = Eigen::Matrix3d::Identity();
  std::vector<DofType> channels;      // animated channels, in file order
  std::vector<ChannelLimits> limits;  // one per channel (unbounded by default)
  EulerOrder rotation_order = EulerOrder::ZYX();
  std::optional<Eigen::Vector3d> end_site;  // tip of a leaf bone in this joint's frame [m]
};

// A tree of joints; guards the invariants parents-before-children, unique names and one
// limits entry per channel.
class Skeleton {
 public:
  // Appends a joint; its parent must already be present (or -1 for the first joint only).
  // Missing limits are filled with unbounded ones. Returns the new joint's index.
  int AddJoint(Joint joint);

  int NumJoints() const { return static_cast<int>(joints_.size()); }
  const Joint& joint(int index) const { return joints_[index]; }
  const std::vector<Joint>& joints() const { return joints_; }
  // Changes limits or end sites; structural fields (name, parent, channels) must not change.
  Joint& mutable_joint(int index) { return joints_[index]; }

  std::optional<int> FindJoint(std::string_view name) const;
  // Like FindJoint but throws InvalidInputError naming the missing joint.
  int JointIndex(std::string_view name) const;
  std::vector<int> Children(int joint) const;

  // Channels of all joints (the length of a motion frame).
  int NumChannels() const { return num_channels_; }
  // Index of joint's first channel in a frame.
  int ChannelOffset(int joint) const { return channel_offsets_[joint]; }
  // Index in a frame of `joint`'s channel of the given type, if it has one.
  std::optional<int> FindChannel(int joint, DofType type) const;

  // Bone tips of a joint: the origins of its children and its end site, in the joint frame.
  std::vector<Eigen::Vector3d> BoneTips(int joint) const;

  // The channel values of the rest pose (all zero).
  Eigen::VectorXd RestFrame() const { return Eigen::VectorXd::Zero(num_channels_); }

  // Throws InvalidInputError if a value is NaN/inf or outside its limits (with `tolerance`),
  // naming the joint, channel and value.
  void CheckFrame(const Eigen::Ref<const Eigen::VectorXd>& frame, double tolerance = 1e-9) const;

 private:
  std::vector<Joint> joints_;
  std::vector<int> channel_offsets_;
  std::unordered_map<std::string, int> index_by_name_;
  int num_channels_ = 0;
};

using FrameMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A sequence of frames for one skeleton.
struct Motion {
  double frame_time = 1.0 / 120.0;  // seconds between frames
  FrameMatrix frames;               // NumFrames() x skeleton.NumChannels()

  int NumFrames() const { return static_cast<int>(frames.rows()); }
  Eigen::VectorXd Frame(int index) const { return frames.row(index).transpose(); }
};

class RandomStream;

// A frame with every channel drawn uniformly within its limits; unbounded sides are replaced by
// +-unbounded_range (radians or metres). For tests, benchmarks and particle initialisation.
Eigen::VectorXd RandomFrameWithinLimits(const Skeleton& skeleton, RandomStream* random,
                                        double unbounded_range = 1.0);

// The rotation R(q) of a joint's channels (see the file comment); `values` points at the joint's
// channels in a frame.
Eigen::Matrix3d JointMotionRotation(const Joint& joint, const double* values);
// parent_from_joint(q) for one joint.
Eigen::Isometry3d ParentFromJoint(const Joint& joint, const double* values);

}  // namespace markerless
