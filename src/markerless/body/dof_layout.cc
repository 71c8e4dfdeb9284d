#include "markerless/body/dof_layout.h"

#include <cassert>
#include <cmath>

#include "markerless/util/error.h"
#include "markerless/util/require.h"

namespace markerless {

Eigen::VectorXd DofLayout::FrameFromState(const Eigen::Ref<const Eigen::VectorXd>& state) const {
  Eigen::VectorXd frame;
  FrameFromState(state, &frame);
  return frame;
}

void DofLayout::FrameFromState(const Eigen::Ref<const Eigen::VectorXd>& state,
                               Eigen::VectorXd* frame) const {
  assert(state.size() == Size());
  *frame = base_frame;
  for (int i = 0; i < Size(); ++i) (*frame)[dofs[i].frame_index] = state[i];
}

Eigen::VectorXd DofLayout::SelectState(const Eigen::Ref<const Eigen::VectorXd>& frame) const {
  MARKERLESS_REQUIRE(frame.size() == base_frame.size(), "a frame has {} values, the layout expects {}",
                   frame.size(), base_frame.size());
  Eigen::VectorXd state(Size());
  for (int i = 0; i < Size(); ++i) state[i] = frame[dofs[i].frame_index];
  return state;
}

void DofLayout::Validate(const Skeleton& skeleton) const {
  MARKERLESS_REQUIRE(base_frame.size() == skeleton.NumChannels(),
                   "the DOF layout's base frame has {} values, the skeleton {} channels",
                   base_frame.size(), skeleton.NumChannels());
  MARKERLESS_REQUIRE(base_frame.allFinite(), "the DOF layout's base frame is not finite");
  std::vector<bool> used(skeleton.NumChannels(), false);
  for (const StateDof& dof : dofs) {
    MARKERLESS_REQUIRE(dof.joint >= 0 && dof.joint < skeleton.NumJoints(),
                     "DOF '{}' names joint index {} of a {}-joint skeleton", dof.name, dof.joint,
                     skeleton.NumJoints());
    const int first = skeleton.ChannelOffset(dof.joint);
    const int count = static_cast<int>(skeleton.joint(dof.joint).channels.size());
    MARKERLESS_REQUIRE(dof.frame_index >= first && dof.frame_index < first + count,
                     "DOF '{}' frame index {} is not a channel of joint '{}'", dof.name,
                     dof.frame_index, skeleton.joint(dof.joint).name);
    MARKERLESS_REQUIRE(!used[dof.frame_index], "DOF '{}' frees channel {} twice", dof.name,
                     dof.frame_index);
    used[dof.frame_index] = true;
    MARKERLESS_REQUIRE(!std::isnan(dof.limits.lower) && !std::isnan(dof.limits.upper) &&
                         dof.limits.lower <= dof.limits.upper,
                     "DOF '{}' has limits [{}, {}]", dof.name, dof.limits.lower, dof.limits.upper);
  }
}

void DofLayout::CheckState(const Eigen::Ref<const Eigen::VectorXd>& state, double tolerance) const {
  MARKERLESS_REQUIRE(state.size() == Size(), "a state has {} values, the layout {} DOF", state.size(),
                   Size());
  for (int i = 0; i < Size(); ++i) {
    MARKERLESS_REQUIRE(std::isfinite(state[i]), "DOF '{}' is {}", dofs[i].name, state[i]);
    MARKERLESS_REQUIRE(state[i] >= dofs[i].limits.lower - tolerance &&
                         state[i] <= dofs[i].limits.upper + tolerance,
                     "DOF '{}' = {} is outside its limits [{}, {}]", dofs[i].name, state[i],
                     dofs[i].limits.lower, dofs[i].limits.upper);
  }
}

DofLayout AllChannelsLayout(const Skeleton& skeleton) {
  DofLayout layout;
  layout.base_frame = skeleton.RestFrame();
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const Joint& joint = skeleton.joint(j);
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      StateDof dof;
      dof.name = joint.name + "." + DofTypeName(joint.channels[c]);
      dof.joint = j;
      dof.frame_index = skeleton.ChannelOffset(j) + static_cast<int>(c);
      dof.limits = joint.limits[c];
      layout.dofs.push_back(dof);
    }
  }
  return layout;
}

}  // namespace markerless
