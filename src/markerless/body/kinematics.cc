#include "markerless/body/kinematics.h"

#include "markerless/util/error.h"

namespace markerless {

void ComputeJointTransforms(const Skeleton& skeleton, const Eigen::Ref<const Eigen::VectorXd>& frame,
                            JointTransforms* world_from_joint) {
  MARKERLESS_CHECK(frame.size() == skeleton.NumChannels(),
                   "a frame has {} values, the skeleton {} channels", frame.size(),
                   skeleton.NumChannels());
  const int num_joints = skeleton.NumJoints();
  if (static_cast<int>(world_from_joint->size()) != num_joints) world_from_joint->resize(num_joints);
  const double* values = frame.data();
  for (int j = 0; j < num_joints; ++j) {
    const Joint& joint = skeleton.joint(j);
    const Eigen::Isometry3d parent_from_joint =
        ParentFromJoint(joint, values + skeleton.ChannelOffset(j));
    (*world_from_joint)[j] =
        joint.parent < 0 ? parent_from_joint : (*world_from_joint)[joint.parent] * parent_from_joint;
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

}  // namespace markerless
