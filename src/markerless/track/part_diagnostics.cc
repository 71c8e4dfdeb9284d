#include "markerless/track/part_diagnostics.h"

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <optional>

#include "markerless/body/joint_map.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

// The second largest of values (the largest when there is one; NaN when empty): a share that at
// least two views agree on (values are reordered).
double SecondLargest(std::vector<double>& values) {
  if (values.empty()) return PartDiagnostics::kNaN;
  if (values.size() == 1) return values[0];
  std::partial_sort(values.begin(), values.begin() + 2, values.end(), std::greater<>());
  return values[1];
}

}  // namespace

const char* TrackedPartName(TrackedPart part) {
  switch (part) {
    case TrackedPart::kTorso:
      return "torso";
    case TrackedPart::kLeftArm:
      return "left_arm";
    case TrackedPart::kRightArm:
      return "right_arm";
    case TrackedPart::kLeftLeg:
      return "left_leg";
    case TrackedPart::kRightLeg:
      return "right_leg";
  }
  return "unknown";
}

BodyPartition MakeBodyPartition(const SkinningModel& model, const DofLayout& layout,
                                std::span<const Eigen::Vector3i> triangles) {
  const Skeleton& skeleton = model.skeleton();
  BodyPartition partition;
  partition.joint_part.assign(skeleton.NumJoints(), static_cast<int>(TrackedPart::kTorso));
  partition.found[static_cast<int>(TrackedPart::kTorso)] = true;
  struct LimbRoot {
    TrackedPart part;
    const char* first;   // preferred root joint
    const char* second;  // fallback
  };
  const LimbRoot roots[] = {{TrackedPart::kLeftArm, "l_sternoclavicular", "l_shoulder"},
                            {TrackedPart::kRightArm, "r_sternoclavicular", "r_shoulder"},
                            {TrackedPart::kLeftLeg, "l_hip", "l_hip"},
                            {TrackedPart::kRightLeg, "r_hip", "r_hip"}};
  for (const LimbRoot& root : roots) {
    std::optional<int> joint = FindJointByCanonicalName(skeleton, root.first);
    if (!joint) joint = FindJointByCanonicalName(skeleton, root.second);
    if (!joint) continue;
    partition.found[static_cast<int>(root.part)] = true;
    partition.joint_part[*joint] = static_cast<int>(root.part);
  }
  // Parents come before children: a joint below a limb root inherits its part.
  std::vector<bool> is_root(skeleton.NumJoints(), false);
  for (int j = 0; j < skeleton.NumJoints(); ++j)
    is_root[j] = partition.joint_part[j] != static_cast<int>(TrackedPart::kTorso);
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const int parent = skeleton.joint(j).parent;
    if (!is_root[j] && parent >= 0) partition.joint_part[j] = partition.joint_part[parent];
  }
  partition.dof_part.resize(layout.Size());
  for (int d = 0; d < layout.Size(); ++d)
    partition.dof_part[d] = partition.joint_part[layout.dofs[d].joint];

  // Vertex part: the part of the joint with the largest weight.
  std::vector<int> vertex_part(model.NumVertices(), static_cast<int>(TrackedPart::kTorso));
  std::vector<float> vertex_weight(model.NumVertices(), -1.0f);
  for (const SkinningGroup& group : model.groups()) {
    const int k = group.num_influences;
    for (int i = 0; i < group.NumVertices(); ++i) {
      const int v = group.vertex[i];
      for (int c = 0; c < k; ++c) {
        const float w = group.weights[i * k + c];
        if (w > vertex_weight[v]) {
          vertex_weight[v] = w;
          vertex_part[v] = partition.joint_part[group.joints[i * k + c]];
        }
      }
    }
  }
  for (const Eigen::Vector3i& t : triangles) {
    MARKERLESS_CHECK(t.minCoeff() >= 0 && t.maxCoeff() < model.NumVertices(),
                     "MakeBodyPartition: triangle ({}, {}, {}) outside the {} vertices", t[0], t[1],
                     t[2], model.NumVertices());
    const int a = vertex_part[t[0]], b = vertex_part[t[1]], c = vertex_part[t[2]];
    const int part = (b == c && a != b) ? b : a;  // the majority, else the first vertex's
    partition.triangles[part].push_back(t);
  }
  return partition;
}

bool PartDiagnosticsOptions::Check(std::string* why) const {
  const auto fail = [&](std::string text) {
    if (why) *why = std::move(text);
    return false;
  };
  if (!(off_threshold > 0 && off_threshold <= 1))
    return fail(fmt::format("part off-silhouette threshold {} outside (0, 1]", off_threshold));
  if (!(unexplained_threshold > 0 && unexplained_threshold <= 1))
    return fail(fmt::format("unexplained-foreground threshold {} outside (0, 1]",
                            unexplained_threshold));
  if (min_part_pixels < 1)
    return fail(fmt::format("min_part_pixels {} must be >= 1", min_part_pixels));
  return true;
}

bool PartDiagnostics::AnySuspect() const {
  return missing_part || std::any_of(suspect.begin(), suspect.end(), [](bool s) { return s; });
}

std::string PartDiagnostics::FlagsString() const {
  std::string text;
  for (int p = 0; p < kNumTrackedParts; ++p) {
    if (!suspect[p]) continue;
    if (!text.empty()) text += '+';
    text += TrackedPartName(static_cast<TrackedPart>(p));
  }
  if (missing_part) text += text.empty() ? "missing" : "+missing";
  return text;
}

PartDiagnoser::PartDiagnoser(const SkinningModel& model, BodyPartition partition,
                             std::span<const Eigen::Vector3i> whole_triangles,
                             PartDiagnosticsOptions options)
    : model_(&model),
      partition_(std::move(partition)),
      whole_triangles_(whole_triangles.begin(), whole_triangles.end()),
      options_(options),
      skin_(model) {
  std::string why;
  if (!options_.Check(&why)) MARKERLESS_THROW(InvalidInputError, "PartDiagnosticsOptions: {}", why);
}

PartDiagnostics PartDiagnoser::Diagnose(const FrameObservations& observations,
                                        const Eigen::Ref<const Eigen::VectorXd>& frame) {
  PoseSkin(*model_, frame, &skin_);
  PartDiagnostics result;
  values_.clear();
  for (const ViewObservation& view : observations.views) {
    if (!view.usable) continue;
    renderer_.Render(view.camera, skin_.vertices, whole_triangles_, &whole_);
    values_.push_back(static_cast<double>(CountAndNot(view.mask, whole_)) /
                      static_cast<double>(view.area));
  }
  result.unexplained = SecondLargest(values_);
  result.missing_part = result.unexplained > options_.unexplained_threshold;
  for (int p = 0; p < kNumTrackedParts; ++p) {
    if (partition_.triangles[p].empty()) continue;
    values_.clear();
    for (const ViewObservation& view : observations.views) {
      if (!view.usable) continue;
      renderer_.Render(view.camera, skin_.vertices, partition_.triangles[p], &part_);
      const std::int64_t covered = part_.Count();
      if (covered < options_.min_part_pixels) continue;
      values_.push_back(static_cast<double>(CountAndNot(part_, view.mask)) /
                        static_cast<double>(covered));
    }
    result.off_silhouette[p] = SecondLargest(values_);
    result.suspect[p] = values_.empty() ? false : result.off_silhouette[p] > options_.off_threshold;
  }
  return result;
}

}  // namespace markerless
