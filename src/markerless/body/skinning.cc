#include "markerless/body/skinning.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "markerless/util/error.h"

namespace markerless {

namespace {

// out = (sum_k w_k S[j_k]) (v0, 1) for vertices with a fixed number K of influences.
template <int K>
void SkinGroupFixed(const SkinningGroup& group, const SkinningMatrices& world_from_bind,
                    Eigen::Vector3f* out) {
  const int n = group.NumVertices();
  const int* joints = group.joints.data();
  const float* weights = group.weights.data();
  const int* vertex = group.vertex.data();
  const Eigen::Vector4f* bind = group.bind_position.data();
  const Eigen::Matrix4f* matrices = world_from_bind.data();
  for (int i = 0; i < n; ++i, joints += K, weights += K) {
    Eigen::Vector4f p;
    if constexpr (K == 1) {
      p = matrices[joints[0]] * bind[i];
    } else {
      Eigen::Matrix4f blended = weights[0] * matrices[joints[0]];
      for (int k = 1; k < K; ++k) blended += weights[k] * matrices[joints[k]];
      p = blended * bind[i];
    }
    out[vertex[i]] = p.head<3>();
  }
}

void SkinGroupGeneric(const SkinningGroup& group, const SkinningMatrices& world_from_bind,
                      Eigen::Vector3f* out) {
  const int n = group.NumVertices();
  const int num_influences = group.num_influences;
  for (int i = 0; i < n; ++i) {
    const int* joints = group.joints.data() + static_cast<std::size_t>(i) * num_influences;
    const float* weights = group.weights.data() + static_cast<std::size_t>(i) * num_influences;
    Eigen::Matrix4f blended = weights[0] * world_from_bind[joints[0]];
    for (int k = 1; k < num_influences; ++k) blended += weights[k] * world_from_bind[joints[k]];
    out[group.vertex[i]] = (blended * group.bind_position[i]).head<3>();
  }
}

// Every group into out[group.vertex[i]].
void SkinGroups(const std::vector<SkinningGroup>& groups, const SkinningMatrices& world_from_bind,
                Eigen::Vector3f* out) {
  for (const SkinningGroup& group : groups) {
    switch (group.num_influences) {
      case 1:
        SkinGroupFixed<1>(group, world_from_bind, out);
        break;
      case 2:
        SkinGroupFixed<2>(group, world_from_bind, out);
        break;
      case 3:
        SkinGroupFixed<3>(group, world_from_bind, out);
        break;
      case 4:
        SkinGroupFixed<4>(group, world_from_bind, out);
        break;
      default:
        SkinGroupGeneric(group, world_from_bind, out);
        break;
    }
  }
}

}  // namespace

SkinningModel::SkinningModel(const BodyModel& body) : skeleton_(body.skeleton) {
  MARKERLESS_CHECK(body.bind_frame.size() == body.skeleton.NumChannels(),
                   "body '{}': bind frame has {} values, skeleton {} channels", body.name,
                   body.bind_frame.size(), body.skeleton.NumChannels());
  MARKERLESS_CHECK(body.bind_frame.allFinite(), "body '{}': bind frame is not finite", body.name);
  body.skin.Validate(body.skeleton.NumJoints());
  num_vertices_ = body.skin.NumVertices();
  triangles_ = body.skin.triangles;

  JointTransforms world_from_joint_bind;
  ComputeJointTransforms(skeleton_, body.bind_frame, &world_from_joint_bind);
  bind_inverse_.resize(skeleton_.NumJoints());
  for (int j = 0; j < skeleton_.NumJoints(); ++j)
    bind_inverse_[j] = world_from_joint_bind[j].inverse().matrix().topRows<3>().cast<float>();

  SkinWeights weights = body.skin.weights;
  weights.Normalize();
  int max_influences = 0;
  for (int v = 0; v < num_vertices_; ++v)
    max_influences = std::max(max_influences, weights.offsets[v + 1] - weights.offsets[v]);
  std::vector<int> group_of_count(max_influences + 1, -1);
  for (int v = 0; v < num_vertices_; ++v) {
    const int begin = weights.offsets[v];
    const int count = weights.offsets[v + 1] - begin;
    if (group_of_count[count] < 0) {
      group_of_count[count] = static_cast<int>(groups_.size());
      groups_.emplace_back().num_influences = count;
    }
    SkinningGroup& group = groups_[group_of_count[count]];
    group.vertex.push_back(v);
    for (int k = begin; k < begin + count; ++k) {
      group.joints.push_back(weights.joints[k]);
      group.weights.push_back(weights.weights[k]);
    }
    const Eigen::Vector3f& v0 = body.skin.vertices[v];
    group.bind_position.emplace_back(v0.x(), v0.y(), v0.z(), 1.0f);
  }
  std::sort(groups_.begin(), groups_.end(), [](const SkinningGroup& a, const SkinningGroup& b) {
    return a.num_influences < b.num_influences;
  });
}

SkinningScratch::SkinningScratch(const SkinningModel& model)
    : world_from_joint(model.NumJoints()),
      world_from_bind(model.NumJoints(), Eigen::Matrix4f::Identity()),
      vertices(model.NumVertices(), Eigen::Vector3f::Zero()) {}

void ComputeSkinningMatrices(const SkinningModel& model, const JointTransforms& world_from_joint,
                             SkinningMatrices* world_from_bind) {
  const int num_joints = model.NumJoints();
  assert(static_cast<int>(world_from_joint.size()) == num_joints);
  if (static_cast<int>(world_from_bind->size()) != num_joints)
    world_from_bind->assign(num_joints, Eigen::Matrix4f::Identity());
  // T_i = world_from_joint_i(q) * joint_from_world_i(bind), composed as affine 3x4 blocks.
  for (int j = 0; j < num_joints; ++j) {
    const Eigen::Matrix3f rotation = world_from_joint[j].linear().cast<float>();
    const Eigen::Vector3f translation = world_from_joint[j].translation().cast<float>();
    const Eigen::Matrix<float, 3, 4>& bind_inverse = model.bind_inverse()[j];
    Eigen::Matrix4f& out = (*world_from_bind)[j];
    out.topLeftCorner<3, 3>().noalias() = rotation * bind_inverse.leftCols<3>();
    out.topRightCorner<3, 1>().noalias() = rotation * bind_inverse.col(3) + translation;
    out.row(3) << 0.0f, 0.0f, 0.0f, 1.0f;
  }
}

void SkinFromJointTransforms(const SkinningModel& model, const JointTransforms& world_from_joint,
                             SkinningScratch* scratch) {
  ComputeSkinningMatrices(model, world_from_joint, &scratch->world_from_bind);
  if (static_cast<int>(scratch->vertices.size()) != model.NumVertices())
    scratch->vertices.resize(model.NumVertices());
  SkinGroups(model.groups(), scratch->world_from_bind, scratch->vertices.data());
}

SkinningSubset::SkinningSubset(const SkinningModel& model, std::span<const int> vertices)
    : num_vertices_(static_cast<int>(vertices.size())) {
  // Where each mesh vertex sits in the model's groups: (group, index in the group).
  std::vector<std::pair<int, int>> place(model.NumVertices(), {-1, -1});
  const std::vector<SkinningGroup>& groups = model.groups();
  for (int g = 0; g < static_cast<int>(groups.size()); ++g)
    for (int i = 0; i < groups[g].NumVertices(); ++i) place[groups[g].vertex[i]] = {g, i};
  std::vector<int> subset_group(groups.size(), -1);
  for (int k = 0; k < num_vertices_; ++k) {
    const int v = vertices[k];
    if (v < 0 || v >= model.NumVertices())
      MARKERLESS_THROW(InvalidInputError, "skinning subset: vertex {} outside the {} vertices", v,
                       model.NumVertices());
    const auto [g, i] = place[v];
    const SkinningGroup& from = groups[g];
    if (subset_group[g] < 0) {
      subset_group[g] = static_cast<int>(groups_.size());
      groups_.emplace_back().num_influences = from.num_influences;
    }
    SkinningGroup& to = groups_[subset_group[g]];
    const int count = from.num_influences;
    to.vertex.push_back(k);
    to.joints.insert(to.joints.end(), from.joints.begin() + i * count,
                     from.joints.begin() + (i + 1) * count);
    to.weights.insert(to.weights.end(), from.weights.begin() + i * count,
                      from.weights.begin() + (i + 1) * count);
    to.bind_position.push_back(from.bind_position[i]);
  }
}

void SkinSubset(const SkinningSubset& subset, const SkinningMatrices& world_from_bind,
                std::vector<Eigen::Vector3f>* vertices) {
  if (static_cast<int>(vertices->size()) != subset.NumVertices())
    vertices->resize(subset.NumVertices());
  SkinGroups(subset.groups(), world_from_bind, vertices->data());
}

void PoseSkin(const SkinningModel& model, const Eigen::Ref<const Eigen::VectorXd>& frame,
              SkinningScratch* scratch) {
  ComputeJointTransforms(model.skeleton(), frame, &scratch->world_from_joint);
  SkinFromJointTransforms(model, scratch->world_from_joint, scratch);
}

void ComputeSkinNormals(const SkinningModel& model, SkinningScratch* scratch) {
  const std::vector<Eigen::Vector3f>& vertices = scratch->vertices;
  MARKERLESS_CHECK(static_cast<int>(vertices.size()) == model.NumVertices(),
                   "ComputeSkinNormals needs posed vertices ({} of {}); call PoseSkin first",
                   vertices.size(), model.NumVertices());
  std::vector<Eigen::Vector3f>& normals = scratch->normals;
  if (normals.size() != vertices.size()) normals.resize(vertices.size());
  std::fill(normals.begin(), normals.end(), Eigen::Vector3f::Zero());
  for (const Eigen::Vector3i& t : model.triangles()) {
    const Eigen::Vector3f& a = vertices[t[0]];
    // |(b - a) x (c - a)| is twice the area, so the sum is area weighted.
    const Eigen::Vector3f n = (vertices[t[1]] - a).cross(vertices[t[2]] - a);
    normals[t[0]] += n;
    normals[t[1]] += n;
    normals[t[2]] += n;
  }
  for (Eigen::Vector3f& n : normals) {
    const float norm = n.norm();
    n = norm > 0.0f ? Eigen::Vector3f(n / norm) : Eigen::Vector3f::Zero();
  }
}

}  // namespace markerless
