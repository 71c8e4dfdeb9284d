// Which part of a tracked pose is wrong, from the silhouettes alone.
//
// Body parts: the skeleton is split into five parts by canonical joint names (body/joint_map.h):
//   left_leg / right_leg   the hip joint (l_hip / r_hip) and every joint below it;
//   left_arm / right_arm   the clavicle (l_sternoclavicular / r_sternoclavicular) or, where the
//                          skeleton has none, the shoulder, and every joint below it;
//   torso                  everything else (root, spine, neck, head).
// A skin triangle belongs to the part most of its vertices belong to, a vertex to the part of the
// joint with its largest skin weight (ties: the first vertex's part). A state DOF belongs to the
// part of its joint.
//
// Diagnosis of a pose x against the observed masks O_v of the usable views v: the body posed at x
// is rendered whole (M_v) and part by part (M_v,p, each part's triangles alone, no culling):
//   unexplained(v)    = |O_v and not M_v| / |O_v|      foreground the model leaves unexplained
//   off(v, p)         = |M_v,p and not O_v| / |M_v,p|  the part's pixels that lie on background
// over the views where the part covers >= min_part_pixels pixels. Per frame:
//   off_silhouette[p] = the second largest over those views of off(v, p)  (NaN when no view has
//                       the part; the largest when one view has it)
//   unexplained       = the second largest over the usable views of unexplained(v)
//   part p suspect    when off_silhouette[p] > off_threshold; a limb lost inside the silhouette
//                     leaves foreground unexplained: missing_part when unexplained >
//                     unexplained_threshold.
// A wrong limb usually overlaps the body in the views that look along its error and sticks out
// in the others, so a share must hold in two views, not in most: the second largest keeps one
// view's segmentation error (a shadow, a dark trouser leg taken for shadow) from flagging a part.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "markerless/body/dof_layout.h"
#include "markerless/body/skinning.h"
#include "markerless/render/silhouette.h"
#include "markerless/track/observation.h"

namespace markerless {

enum class TrackedPart { kTorso = 0, kLeftArm, kRightArm, kLeftLeg, kRightLeg };
inline constexpr int kNumTrackedParts = 5;
// "torso", "left_arm", "right_arm", "left_leg", "right_leg".
const char* TrackedPartName(TrackedPart part);

struct BodyPartition {
  std::vector<int> joint_part;  // per skeleton joint: a TrackedPart as int
  std::vector<int> dof_part;    // per state DOF
  std::array<std::vector<Eigen::Vector3i>, kNumTrackedParts> triangles;  // skin triangles per part
  // True when every limb was found in the skeleton (else that limb's joints are torso).
  std::array<bool, kNumTrackedParts> found{};
};

// The partition of a skinned body and its tracking layout (file comment). `triangles` are the
// triangles to split (the skin's, or SilhouetteEnergy::render_triangles()).
BodyPartition MakeBodyPartition(const SkinningModel& model, const DofLayout& layout,
                                std::span<const Eigen::Vector3i> triangles);

struct PartDiagnosticsOptions {
  double off_threshold = 0.35;          // a part is suspect above this off-silhouette share
  double unexplained_threshold = 0.15;  // missing_part above this unexplained share
  int min_part_pixels = 6;              // views where a part covers fewer pixels are not used
  bool Check(std::string* why = nullptr) const;  // thresholds in (0, 1], min_part_pixels >= 1
};

struct PartDiagnostics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::array<double, kNumTrackedParts> off_silhouette{kNaN, kNaN, kNaN, kNaN, kNaN};
  double unexplained = kNaN;
  std::array<bool, kNumTrackedParts> suspect{};
  bool missing_part = false;
  bool AnySuspect() const;  // a suspect part or missing_part
  // The flags as one token: part names joined by '+', "missing" for missing_part, "" when none.
  std::string FlagsString() const;
};

// Renders and compares (file comment). Holds its own scratch: not thread-safe, one per thread.
class PartDiagnoser {
 public:
  // Keeps a pointer to `model` (must outlive this). InvalidInputError for bad options.
  PartDiagnoser(const SkinningModel& model, BodyPartition partition,
                std::span<const Eigen::Vector3i> whole_triangles, PartDiagnosticsOptions options = {});

  const BodyPartition& partition() const { return partition_; }
  const PartDiagnosticsOptions& options() const { return options_; }

  // Diagnosis of a full skeleton frame against the usable views.
  PartDiagnostics Diagnose(const FrameObservations& observations,
                           const Eigen::Ref<const Eigen::VectorXd>& frame);

 private:
  const SkinningModel* model_;
  BodyPartition partition_;
  std::vector<Eigen::Vector3i> whole_triangles_;
  PartDiagnosticsOptions options_;
  SkinningScratch skin_;
  SilhouetteRenderer renderer_;
  BitMask whole_, part_;
  std::vector<double> values_;
};

}  // namespace markerless
