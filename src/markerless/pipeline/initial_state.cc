#include "markerless/pipeline/initial_state.h"

#include <Eigen/SVD>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "markerless/body/kinematics.h"
#include "markerless/geometry/rotation.h"
#include "markerless/io/tracking_result.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

namespace fs = std::filesystem;

Eigen::Isometry3d RigidAlignment(const std::array<Eigen::Vector3d, kNumEvalJoints>& a,
                                 const std::array<Eigen::Vector3d, kNumEvalJoints>& b) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (int i = 0; i < kNumEvalJoints; ++i) {
    ca += a[i] / kNumEvalJoints;
    cb += b[i] / kNumEvalJoints;
  }
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();  // H = sum (a_i - ca)(b_i - cb)^T
  for (int i = 0; i < kNumEvalJoints; ++i) h += (a[i] - ca) * (b[i] - cb).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  Eigen::Isometry3d b_from_a = Eigen::Isometry3d::Identity();
  b_from_a.linear() = svd.matrixV() * d * svd.matrixU().transpose();  // R = V D U^T
  b_from_a.translation() = cb - b_from_a.linear() * ca;
  return b_from_a;
}


Eigen::VectorXd AlignedBaseState(const BodyModel& body, const EvalJointSet& eval_set,
                                 const std::array<Eigen::Vector3d, kNumEvalJoints>& target) {
  const Skeleton& skeleton = body.skeleton;
  Eigen::VectorXd frame = body.layout.base_frame;
  const Joint& root = skeleton.joint(0);
  std::array<std::optional<int>, 6> channel;
  for (int k = 0; k < 6; ++k) channel[k] = skeleton.FindChannel(0, static_cast<DofType>(k));
  if (!std::all_of(channel.begin(), channel.end(), [](const auto& c) { return c.has_value(); }))
    return body.layout.SelectState(frame);
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, frame, &world_from_joint);
  const Eigen::Isometry3d w = RigidAlignment(EvalJointPositions(eval_set, world_from_joint), target);
  const Eigen::Matrix3d rotation =
      root.parent_from_joint_rest.transpose() * w.linear() * root.parent_from_joint_rest *
      JointMotionRotation(root, frame.data() + skeleton.ChannelOffset(0));
  const Eigen::Vector3d angles = EulerFromRotation(rotation, root.rotation_order);
  for (int k = 0; k < 3; ++k) {
    const Axis axis = root.rotation_order.axes[k];
    frame[*channel[3 + static_cast<int>(axis)]] = angles[k];
  }
  Eigen::Vector3d t(frame[*channel[0]], frame[*channel[1]], frame[*channel[2]]);
  t = w.linear() * (root.offset_in_parent + t) + w.translation() - root.offset_in_parent;
  for (int k = 0; k < 3; ++k) frame[*channel[k]] = t[k];
  return body.layout.SelectState(frame);
}

std::array<Eigen::Vector3d, kNumEvalJoints> TruthJointsOfFrame(const GroundTruthJoints& truth,
                                                              int frame) {
  std::array<Eigen::Vector3d, kNumEvalJoints> points;
  for (int i = 0; i < kNumEvalJoints; ++i) {
    const std::string name = EvalJointName(static_cast<EvalJoint>(i));
    const auto it = std::find(truth.joint_names.begin(), truth.joint_names.end(), name);
    MARKERLESS_REQUIRE(it != truth.joint_names.end(),
                     "the capture's ground-truth joints lack evaluation joint '{}'", name);
    points[i] = truth.positions[frame][it - truth.joint_names.begin()];
  }
  return points;
}

Eigen::VectorXd ReadInitialState(const fs::path& path, const DofLayout& layout) {
  const std::string extension = LowerExtension(path);
  if (extension == ".csv") {
    std::vector<int> frames;
    std::vector<Eigen::VectorXd> states;
    ReadStateCsv(path, layout, &frames, &states);
    if (states.empty()) throw ParseError(path.string(), 0, "no state row after the header");
    return states.front();
  }
  MARKERLESS_REQUIRE(extension == ".json", "--init {}: a pose file is .csv (state.csv format) or .json",
                   path.string());
  const std::string text = ReadFileToString(path);
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& error) {  // parse errors, numbers that overflow
    throw ParseError(path.string(), 0, fmt::format("malformed JSON: {}", error.what()));
  }
  if (!root.is_object())
    throw ParseError(path.string(), 0, "expected an object {\"<dof name>\": value, ...}");
  Eigen::VectorXd state = layout.SelectState(layout.base_frame);
  for (const auto& [key, value] : root.items()) {
    const auto it = std::find_if(layout.dofs.begin(), layout.dofs.end(),
                                 [&](const StateDof& dof) { return dof.name == key; });
    if (it == layout.dofs.end())
      throw ParseError(path.string(), 0,
                       fmt::format("'{}' is not a DOF of the body's layout (e.g. '{}')", key,
                                   layout.dofs.front().name));
    if (!value.is_number() || !std::isfinite(value.get<double>()))
      throw ParseError(path.string(), 0,
                       fmt::format("'{}': expected a finite number, got {}", key, value.dump()));
    state[it - layout.dofs.begin()] = value.get<double>();
  }
  return state;
}

}  // namespace markerless
