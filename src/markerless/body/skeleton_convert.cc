#include "markerless/body/skeleton_convert.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include "markerless/body/kinematics.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

// Offsets closer than this [m] count as one bone tip. Half of the 1e-9 m that IsAsfCompatible
// (io/asf_amc.h) allows between siblings, so that any two members of a group pass it.
constexpr double kSameOffsetTolerance = 0.5e-9;

bool IsIdentity(const Eigen::Matrix3d& rotation, double tolerance) {
  return (rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= tolerance;
}

bool SameOffset(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a - b).norm() <= kSameOffsetTolerance;
}

// x + 2 pi k with the integer k that brings it nearest to `target`.
double UnwrapNear(double x, double target) {
  const double two_pi = 2.0 * std::numbers::pi;
  return x + two_pi * std::round((target - x) / two_pi);
}

// Euler angles of `rotation` in `order` nearest to `previous` (sum of absolute differences):
// R_i(a) R_j(b) R_k(c) = R_i(a + pi) R_j(pi - b) R_k(c + pi), and each angle may move by 2 pi.
Eigen::Vector3d EulerNear(const Eigen::Matrix3d& rotation, EulerOrder order,
                          const Eigen::Vector3d& previous) {
  const Eigen::Vector3d first = EulerFromRotation(rotation, order);
  const Eigen::Vector3d second(first[0] + std::numbers::pi, std::numbers::pi - first[1],
                               first[2] + std::numbers::pi);
  Eigen::Vector3d best = first;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& candidate : {first, second}) {
    Eigen::Vector3d unwrapped;
    for (int k = 0; k < 3; ++k) unwrapped[k] = UnwrapNear(candidate[k], previous[k]);
    const double cost = (unwrapped - previous).cwiseAbs().sum();
    if (cost < best_cost) {
      best_cost = cost;
      best = unwrapped;
    }
  }
  return best;
}

// How ToIdentityRest maps one joint's channels.
struct ChannelPlan {
  bool has_translation = false;
  bool keep_translation = false;  // G_parent = I: the translation channels carry over unchanged
  bool has_rotation = false;
  bool copy_rotation = false;     // G_j = I and the angles carry over unchanged
};

}  // namespace

bool HasIdentityRest(const Skeleton& skeleton, double tolerance) {
  for (const Joint& joint : skeleton.joints())
    if (!IsIdentity(joint.parent_from_joint_rest, tolerance)) return false;
  return true;
}

SkeletonMotion ToIdentityRest(const Skeleton& skeleton, const Motion& motion, EulerOrder order) {
  MARKERLESS_CHECK(motion.frames.cols() == skeleton.NumChannels(),
                   "the motion has {} values per frame, the skeleton {} channels",
                   motion.frames.cols(), skeleton.NumChannels());
  const int num_joints = skeleton.NumJoints();
  std::vector<Eigen::Matrix3d> world_from_joint_rest(num_joints);  // G_j
  std::vector<ChannelPlan> plans(num_joints);
  SkeletonMotion result;
  for (int j = 0; j < num_joints; ++j) {
    const Joint& joint = skeleton.joint(j);
    const Eigen::Matrix3d world_from_parent_rest =
        joint.parent < 0 ? Eigen::Matrix3d::Identity() : world_from_joint_rest[joint.parent];
    world_from_joint_rest[j] = world_from_parent_rest * joint.parent_from_joint_rest;
    const Eigen::Matrix3d& g = world_from_joint_rest[j];

    Joint converted;
    converted.name = joint.name;
    converted.parent = joint.parent;
    converted.offset_in_parent = world_from_parent_rest * joint.offset_in_parent;
    converted.rotation_order = order;
    if (joint.end_site) converted.end_site = g * *joint.end_site;

    ChannelPlan& plan = plans[j];
    int num_rotations = 0;
    for (DofType type : joint.channels) {
      if (IsRotation(type)) ++num_rotations;
      else plan.has_translation = true;
    }
    if (plan.has_translation) {
      plan.keep_translation = IsIdentity(world_from_parent_rest, 1e-12);
      if (plan.keep_translation) {
        for (std::size_t c = 0; c < joint.channels.size(); ++c) {
          if (IsRotation(joint.channels[c])) continue;
          converted.channels.push_back(joint.channels[c]);
          converted.limits.push_back(joint.limits[c]);
        }
      } else {
        for (DofType type : {DofType::kTx, DofType::kTy, DofType::kTz}) {
          converted.channels.push_back(type);
          converted.limits.emplace_back();
        }
      }
    }
    if (num_rotations > 0) {
      plan.has_rotation = true;
      plan.copy_rotation =
          IsIdentity(g, 1e-12) && (joint.rotation_order == order || num_rotations == 1);
      for (Axis axis : order.axes) {
        const DofType type = static_cast<DofType>(static_cast<int>(DofType::kRx) +
                                                  static_cast<int>(axis));
        converted.channels.push_back(type);
        ChannelLimits limits;  // unbounded
        if (plan.copy_rotation) {
          limits = {0.0, 0.0};  // the joint could not turn about this axis ...
          for (std::size_t c = 0; c < joint.channels.size(); ++c)
            if (joint.channels[c] == type) limits = joint.limits[c];  // ... unless it had it
        }
        converted.limits.push_back(limits);
      }
    }
    result.skeleton.AddJoint(std::move(converted));
  }

  const Skeleton& out = result.skeleton;
  result.motion.frame_time = motion.frame_time;
  result.motion.frames.resize(motion.NumFrames(), out.NumChannels());
  for (int j = 0; j < num_joints; ++j) {
    const Joint& joint = skeleton.joint(j);
    const ChannelPlan& plan = plans[j];
    const Eigen::Matrix3d& g = world_from_joint_rest[j];
    const Eigen::Matrix3d world_from_parent_rest =
        joint.parent < 0 ? Eigen::Matrix3d::Identity() : world_from_joint_rest[joint.parent];
    Eigen::Vector3d previous = Eigen::Vector3d::Zero();
    for (int f = 0; f < motion.NumFrames(); ++f) {
      const double* in = motion.frames.row(f).data() + skeleton.ChannelOffset(j);
      double* o = result.motion.frames.row(f).data() + out.ChannelOffset(j);
      int next = 0;
      if (plan.has_translation) {
        Eigen::Vector3d t = Eigen::Vector3d::Zero();
        for (std::size_t c = 0; c < joint.channels.size(); ++c) {
          if (IsRotation(joint.channels[c])) continue;
          if (plan.keep_translation) o[next++] = in[c];
          t[static_cast<int>(DofAxis(joint.channels[c]))] = in[c];
        }
        if (!plan.keep_translation) {
          const Eigen::Vector3d rotated = world_from_parent_rest * t;  // t' = G_parent t
          for (int k = 0; k < 3; ++k) o[next++] = rotated[k];
        }
      }
      if (!plan.has_rotation) continue;
      if (plan.copy_rotation) {
        double angle_about[3] = {0.0, 0.0, 0.0};
        for (std::size_t c = 0; c < joint.channels.size(); ++c)
          if (IsRotation(joint.channels[c]))
            angle_about[static_cast<int>(DofAxis(joint.channels[c]))] = in[c];
        for (Axis axis : order.axes) o[next++] = angle_about[static_cast<int>(axis)];
      } else {
        // R' = G_j R(q) G_j^-1.
        const Eigen::Matrix3d rotation = g * JointMotionRotation(joint, in) * g.transpose();
        previous = EulerNear(rotation, order, previous);
        for (int k = 0; k < 3; ++k) o[next++] = previous[k];
      }
    }
  }
  return result;
}

SkeletonMotion ToAsfCompatible(const Skeleton& skeleton, const Motion& motion) {
  MARKERLESS_CHECK(motion.frames.cols() == skeleton.NumChannels(),
                   "the motion has {} values per frame, the skeleton {} channels",
                   motion.frames.cols(), skeleton.NumChannels());
  const int num_joints = skeleton.NumJoints();
  std::unordered_set<std::string> names;
  for (const Joint& joint : skeleton.joints()) names.insert(joint.name);
  auto unique_name = [&names](const std::string& base) {
    std::string name = base;
    for (int k = 2; names.count(name) != 0; ++k) name = base + "_" + std::to_string(k);
    names.insert(name);
    return name;
  };

  // Per joint: its bone tip (the offset its children share) and, per child, the group of children
  // starting at the same point (-1: at the tip).
  std::vector<std::optional<Eigen::Vector3d>> tip(num_joints);
  std::vector<int> group_of(num_joints, -1);
  std::vector<std::vector<Eigen::Vector3d>> group_offsets(num_joints);
  for (int p = 0; p < num_joints; ++p) {
    const std::vector<int> children = skeleton.Children(p);
    std::vector<Eigen::Vector3d>& offsets = group_offsets[p];
    std::vector<int> counts;
    for (int c : children) {
      const Eigen::Vector3d& offset = skeleton.joint(c).offset_in_parent;
      int g = 0;
      while (g < static_cast<int>(offsets.size()) && !SameOffset(offsets[g], offset)) ++g;
      if (g == static_cast<int>(offsets.size())) {
        offsets.push_back(offset);
        counts.push_back(0);
      }
      ++counts[g];
      group_of[c] = g;
    }
    if (skeleton.joint(p).parent < 0) {
      tip[p] = Eigen::Vector3d::Zero();
    } else if (!offsets.empty()) {
      int largest = 0;
      for (int g = 1; g < static_cast<int>(counts.size()); ++g)
        if (counts[g] > counts[largest]) largest = g;
      tip[p] = offsets[largest];
    }
    for (int c : children)
      if (SameOffset(offsets[group_of[c]], *tip[p])) group_of[c] = -1;
  }

  SkeletonMotion result;
  Skeleton& out = result.skeleton;
  std::vector<int> new_index(num_joints, -1);
  std::vector<std::vector<int>> connector(num_joints);  // [parent][group] -> new index
  for (int p = 0; p < num_joints; ++p) connector[p].assign(group_offsets[p].size(), -1);
  for (int j = 0; j < num_joints; ++j) {
    Joint joint = skeleton.joint(j);
    const int p = joint.parent;
    if (p >= 0) {
      joint.parent = new_index[p];
      const int g = group_of[j];
      if (g >= 0) {
        // Children starting away from the parent's tip hang from a connector at the tip.
        if (connector[p][g] < 0) {
          Joint link;
          link.name = unique_name(skeleton.joint(p).name + "_to_" + skeleton.joint(j).name);
          link.parent = new_index[p];
          link.offset_in_parent = *tip[p];
          connector[p][g] = out.AddJoint(std::move(link));
        }
        joint.parent = connector[p][g];
        joint.offset_in_parent -= *tip[p];
      }
    }
    // The end site of the root or of a joint with children becomes its own leaf at the tip.
    std::optional<Eigen::Vector3d> moved_end_site;
    if (joint.end_site && tip[j]) {
      moved_end_site = *joint.end_site - *tip[j];
      joint.end_site.reset();
    }
    const std::string name = joint.name;
    new_index[j] = out.AddJoint(std::move(joint));
    if (moved_end_site) {
      Joint end;
      end.name = unique_name(name + "_to_end");
      end.parent = new_index[j];
      end.offset_in_parent = *tip[j];
      end.end_site = *moved_end_site;
      out.AddJoint(std::move(end));
    }
  }
  result.motion = motion;
  return result;
}

SkeletonMotion AlignHingeAxes(const Skeleton& skeleton, const Motion& motion,
                              const std::vector<HingeAxis>& hinges,
                              std::vector<std::pair<int, double>>* aligned) {
  MARKERLESS_CHECK(motion.frames.cols() == skeleton.NumChannels(),
                   "the motion has {} values per frame, the skeleton {} channels",
                   motion.frames.cols(), skeleton.NumChannels());
  const int num_joints = skeleton.NumJoints();
  if (aligned) aligned->clear();
  JointTransforms rest;  // world_from_joint at the rest pose (its rotation: G_j)
  ComputeJointTransforms(skeleton, skeleton.RestFrame(), &rest);
  // B per joint (identity where nothing changes).
  std::vector<Eigen::Matrix3d> alignment(num_joints, Eigen::Matrix3d::Identity());
  std::vector<char> changed(num_joints, 0);
  for (const HingeAxis& hinge : hinges) {
    MARKERLESS_CHECK(hinge.joint >= 0 && hinge.joint < num_joints, "hinge joint {} out of range",
                     hinge.joint);
    const Joint& joint = skeleton.joint(hinge.joint);
    int rotations = 0;
    for (DofType type : joint.channels) rotations += IsRotation(type) ? 1 : 0;
    bool child_translates = false;
    for (int child : skeleton.Children(hinge.joint))
      for (DofType type : skeleton.joint(child).channels)
        child_translates = child_translates || !IsRotation(type);
    if (rotations < 3 || child_translates || changed[hinge.joint]) continue;
    const Eigen::Vector3d axis =
        (rest[hinge.joint].linear().transpose() * hinge.axis_in_world).normalized();
    int closest = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(axis[k]) > std::abs(axis[closest])) closest = k;
    const double angle = std::acos(std::min(1.0, std::abs(axis[closest])));
    if (angle <= 1e-9) continue;
    const Eigen::Vector3d target = axis[closest] < 0 ? Eigen::Vector3d(-axis) : axis;
    alignment[hinge.joint] =
        RotationBetweenDirections(Eigen::Vector3d::Unit(closest), target);  // B e_k = s a_j
    changed[hinge.joint] = 1;
    if (aligned) aligned->emplace_back(hinge.joint, angle);
  }

  SkeletonMotion result;
  for (int j = 0; j < num_joints; ++j) {
    Joint joint = skeleton.joint(j);
    const Eigen::Matrix3d& b = alignment[j];
    Eigen::Matrix3d parent_b_inverse = Eigen::Matrix3d::Identity();
    if (joint.parent >= 0) parent_b_inverse = alignment[joint.parent].transpose();
    joint.offset_in_parent = parent_b_inverse * joint.offset_in_parent;
    joint.parent_from_joint_rest = parent_b_inverse * joint.parent_from_joint_rest * b;
    if (joint.end_site) joint.end_site = b.transpose() * *joint.end_site;
    if (changed[j]) {
      for (std::size_t c = 0; c < joint.channels.size(); ++c)
        if (IsRotation(joint.channels[c])) joint.limits[c] = ChannelLimits{};
    }
    result.skeleton.AddJoint(std::move(joint));
  }
  result.motion = motion;
  for (int j = 0; j < num_joints; ++j) {
    if (!changed[j]) continue;
    const Joint& joint = skeleton.joint(j);
    const Eigen::Matrix3d& b = alignment[j];
    Eigen::Vector3d previous = Eigen::Vector3d::Zero();
    for (int f = 0; f < motion.NumFrames(); ++f) {
      double* values = result.motion.frames.row(f).data() + skeleton.ChannelOffset(j);
      // R'(q') = B^-1 R(q) B.
      const Eigen::Matrix3d rotation = b.transpose() * JointMotionRotation(joint, values) * b;
      previous = EulerNear(rotation, joint.rotation_order, previous);
      for (std::size_t c = 0; c < joint.channels.size(); ++c) {
        if (!IsRotation(joint.channels[c])) continue;
        const Axis axis = DofAxis(joint.channels[c]);
        for (int k = 0; k < 3; ++k)
          if (joint.rotation_order.axes[k] == axis) values[c] = previous[k];
      }
    }
  }
  return result;
}

}  // namespace markerless
