// The tracker's initial state: fitted to a capture's ground-truth joints (`--init truth`, as the
// paper does) or read from a pose file (`--init FILE`).
//
// Truth: the layout's base state rigidly aligned to the 15 ground-truth joints of the frame
// (Kabsch: root rotation and translation, AlignedBaseState), then FitStateToPositions.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <filesystem>

#include "markerless/body/body_model.h"
#include "markerless/body/dof_layout.h"
#include "markerless/body/joint_map.h"
#include "markerless/io/capture.h"

namespace markerless {

// Kabsch: the rigid motion x -> R x + t minimising sum |R a_i + t - b_i|^2.
Eigen::Isometry3d RigidAlignment(const std::array<Eigen::Vector3d, kNumEvalJoints>& a,
                                 const std::array<Eigen::Vector3d, kNumEvalJoints>& b);

// The base state moved rigidly onto the target joints through the root's channels, when the root
// has all three rotation and translation channels (else the base state unchanged):
//   world_from_root = T(offset + t) rest R(q);  after W = (R_w, t_w):
//   R(q') = rest^-1 R_w rest R(q),  t' = R_w (offset + t) + t_w - offset.
Eigen::VectorXd AlignedBaseState(const BodyModel& body, const EvalJointSet& eval_set,
                                 const std::array<Eigen::Vector3d, kNumEvalJoints>& target);

// The capture's ground-truth joints of one frame, in EvalJoint order (matched by name);
// InvalidInputError when an evaluation joint is not among truth.joint_names.
std::array<Eigen::Vector3d, kNumEvalJoints> TruthJointsOfFrame(const GroundTruthJoints& truth,
                                                              int frame);

// A state from a pose file: state.csv format (first row) or JSON {"<dof name>": value} (DOFs not
// named keep the layout's base values). ParseError naming the file for a bad file;
// InvalidInputError for another extension.
Eigen::VectorXd ReadInitialState(const std::filesystem::path& path, const DofLayout& layout);

}  // namespace markerless
