// The tracking state: which skeleton channels are free, with their limits.
//
// A state vector x has one entry per StateDof; FrameFromState writes x into a full frame whose
// other channels keep the layout's base_frame values. Rotations in radians, translations in
// metres (the skeleton's units).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "markerless/body/skeleton.h"

namespace markerless {

struct StateDof {
  std::string name;      // "<joint>.<channel>", e.g. "lfemur.Rx"
  int joint = -1;        // skeleton joint index
  int frame_index = -1;  // index of the channel in a full frame
  ChannelLimits limits;  // allowed range in the state (within the channel's own limits)
  bool operator==(const StateDof&) const = default;
};

struct DofLayout {
  std::vector<StateDof> dofs;
  Eigen::VectorXd base_frame;  // values of the channels that are not free (size NumChannels)

  int Size() const { return static_cast<int>(dofs.size()); }
  // base_frame with the state's values written into its free channels.
  Eigen::VectorXd FrameFromState(const Eigen::Ref<const Eigen::VectorXd>& state) const;
  void FrameFromState(const Eigen::Ref<const Eigen::VectorXd>& state, Eigen::VectorXd* frame) const;
  // The free channels' values of a full frame (a plain selection, no fitting).
  Eigen::VectorXd SelectState(const Eigen::Ref<const Eigen::VectorXd>& frame) const;
  // Throws InvalidInputError unless the layout fits the skeleton (indices, sizes, limits).
  void Validate(const Skeleton& skeleton) const;
  // Throws InvalidInputError naming the DOF and value when the state is NaN or outside limits.
  void CheckState(const Eigen::Ref<const Eigen::VectorXd>& state, double tolerance = 1e-9) const;
};

// A layout that frees every channel of the skeleton, with the skeleton's limits.
DofLayout AllChannelsLayout(const Skeleton& skeleton);

}  // namespace markerless
