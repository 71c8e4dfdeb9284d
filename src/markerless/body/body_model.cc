#include "markerless/body/body_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "markerless/util/error.h"
#include "markerless/util/require.h"

namespace markerless {

void SkinWeights::AddVertex(const std::vector<std::pair<int, float>>& influences) {
  for (const auto& [joint, weight] : influences) {
    if (weight == 0.0f) continue;
    joints.push_back(joint);
    weights.push_back(weight);
  }
  offsets.push_back(static_cast<int>(joints.size()));
}

void SkinWeights::Normalize() {
  for (int v = 0; v < NumVertices(); ++v) {
    double sum = 0.0;
    for (int k = offsets[v]; k < offsets[v + 1]; ++k) {
      MARKERLESS_REQUIRE(std::isfinite(weights[k]) && weights[k] >= 0.0f,
                       "vertex {} has skin weight {} for joint {}", v, weights[k], joints[k]);
      sum += weights[k];
    }
    MARKERLESS_REQUIRE(sum > 0.0, "vertex {} has no skin weight (sum {})", v, sum);
    for (int k = offsets[v]; k < offsets[v + 1]; ++k)
      weights[k] = static_cast<float>(weights[k] / sum);
  }
}

void SkinWeights::Prune(int max_influences) {
  MARKERLESS_REQUIRE(max_influences >= 1, "cannot prune skin weights to {} influences per vertex",
                   max_influences);
  SkinWeights pruned;
  std::vector<std::pair<int, float>> row;
  for (int v = 0; v < NumVertices(); ++v) {
    row.clear();
    for (int k = offsets[v]; k < offsets[v + 1]; ++k) row.emplace_back(joints[k], weights[k]);
    std::stable_sort(row.begin(), row.end(),
                     [](const auto& a, const auto& b) { return a.second > b.second; });
    if (static_cast<int>(row.size()) > max_influences) row.resize(max_influences);
    pruned.AddVertex(row);
  }
  *this = std::move(pruned);
}

void SkinMesh::Validate(int num_joints) const {
  const int n = NumVertices();
  for (int v = 0; v < n; ++v)
    MARKERLESS_REQUIRE(vertices[v].allFinite(), "skin vertex {} is not finite", v);
  for (int t = 0; t < NumTriangles(); ++t)
    for (int k = 0; k < 3; ++k)
      MARKERLESS_REQUIRE(triangles[t][k] >= 0 && triangles[t][k] < n,
                       "triangle {} names vertex {} of a {}-vertex mesh", t, triangles[t][k], n);
  MARKERLESS_REQUIRE(weights.NumVertices() == n, "skin weights cover {} vertices, the mesh has {}",
                   weights.NumVertices(), n);
  // The compressed rows must index inside joints/weights before any row is read.
  MARKERLESS_REQUIRE(weights.offsets.front() == 0 && weights.joints.size() == weights.weights.size() &&
                       weights.offsets.back() == static_cast<int>(weights.joints.size()),
                   "skin weights are malformed: offsets run from {} to {}, {} joints, {} weights",
                   weights.offsets.front(), weights.offsets.back(), weights.joints.size(),
                   weights.weights.size());
  for (int v = 0; v < n; ++v) {
    MARKERLESS_REQUIRE(weights.offsets[v + 1] > weights.offsets[v], "skin vertex {} has no weights",
                     v);
    for (int k = weights.offsets[v]; k < weights.offsets[v + 1]; ++k)
      MARKERLESS_REQUIRE(weights.joints[k] >= 0 && weights.joints[k] < num_joints,
                       "skin vertex {} is weighted to joint {} of a {}-joint skeleton", v,
                       weights.joints[k], num_joints);
  }
}

void BodyModel::Validate() const {
  MARKERLESS_REQUIRE(bind_frame.size() == skeleton.NumChannels(),
                   "body '{}': bind frame has {} values, skeleton {} channels", name,
                   bind_frame.size(), skeleton.NumChannels());
  MARKERLESS_REQUIRE(bind_frame.allFinite(), "body '{}': bind frame is not finite", name);
  skin.Validate(skeleton.NumJoints());
  layout.Validate(skeleton);
}

}  // namespace markerless
