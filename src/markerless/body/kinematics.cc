#include "markerless/body/kinematics.h"

#include "markerless/util/error.h"

namespace markerless {

void ComputeJointTransforms(const Skeleton& skeleton,
                            const Eigen::Ref<const Eigen::VectorXd>& frame,
                            JointTransforms* world_from_joint) {
  MARKERLESS_CHECK(frame.size() == skeleton.NumChannels(),
                   "a frame has {} values, the skeleton {} channels", frame.size(),
                   skeleton.NumChannels());
  const int num_joints = skeleton.NumJoints();
  if (static_cast<int>(world_from_joint->size()) != num_joints)
    world_from_joint->resize(num_joints);
  const double* values = frame.data();
  for (int j = 0; j < num_joints; ++j) {
    const Joint& joint = skeleton.joint(j);
    const Eigen::Isometry3d parent_from_joint =
        ParentFromJoint(joint, values + skeleton.ChannelOffset(j));
    (*world_from_joint)[j] = joint.parent < 0
                                 ? parent_from_joint
                                 : (*world_from_joint)[joint.parent] * parent_from_joint;
  }
}

std::vector<Eigen::Vector3d> ComputeJointPositions(const Skeleton& skeleton,
                                                   const Eigen::Ref<const Eigen::VectorXd>& frame) {
  JointTransforms transforms;
  ComputeJointTransforms(skeleton, frame, &transforms);
  std::vector<Eigen::Vector3d> positions(transforms.size());
  for (std::size_t j = 0; j < transforms.size(); ++j) positions[j] = transforms[j].translation();
  return positions;
}

Eigen::Vector3d EndSitePosition(const Skeleton& skeleton, const JointTransforms& world_from_joint,
                                int joint) {
  const auto& end_site = skeleton.joint(joint).end_site;
  if (!end_site) return world_from_joint[joint].translation();
  return world_from_joint[joint] * *end_site;
}

double MaxJointPositionDifference(const Skeleton& a, const Motion& motion_a, const Skeleton& b,
                                  const Motion& motion_b) {
  MARKERLESS_CHECK(motion_a.NumFrames() == motion_b.NumFrames(),
                   "the motions have {} and {} frames", motion_a.NumFrames(), motion_b.NumFrames());
  MARKERLESS_CHECK(a.NumJoints() > 0 && b.NumJoints() > 0, "cannot compare an empty skeleton");
  std::vector<int> match(a.NumJoints(), 0), end_match(a.NumJoints(), 0);
  for (int j = 0; j < a.NumJoints(); ++j) {
    const std::string& name = a.joint(j).name;
    match[j] = j == 0 ? 0 : b.JointIndex(name);
    end_match[j] = match[j];
    if (a.joint(j).end_site && !b.joint(match[j]).end_site)
      end_match[j] = b.FindJoint(name + "_to_end").value_or(match[j]);
  }
  JointTransforms transforms_a, transforms_b;
  double worst = 0.0;
  for (int f = 0; f < motion_a.NumFrames(); ++f) {
    ComputeJointTransforms(a, motion_a.Frame(f), &transforms_a);
    ComputeJointTransforms(b, motion_b.Frame(f), &transforms_b);
    for (int j = 0; j < a.NumJoints(); ++j) {
      const double origin_error =
          (transforms_a[j].translation() - transforms_b[match[j]].translation()).norm();
      const double end_error =
          (EndSitePosition(a, transforms_a, j) - EndSitePosition(b, transforms_b, end_match[j]))
              .norm();
      worst = std::max({worst, origin_error, end_error});
    }
  }
  return worst;
}

}  // namespace markerless
