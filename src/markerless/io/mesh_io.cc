#include "markerless/io/mesh_io.h"

#include <assimp/commonMetaData.h>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <optional>
#include <ostream>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

namespace {

Eigen::Matrix4d ToEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;  // aiMatrix4x4 is row-major: a1..a4 is the first row
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

// A numeric metadata entry of any numeric type.
std::optional<double> MetadataNumber(const aiScene& scene, const char* key) {
  if (scene.mMetaData == nullptr) return std::nullopt;
  const aiMetadataEntry* entry = nullptr;
  for (unsigned i = 0; i < scene.mMetaData->mNumProperties; ++i)
    if (std::strcmp(scene.mMetaData->mKeys[i].C_Str(), key) == 0)
      entry = &scene.mMetaData->mValues[i];
  if (entry == nullptr || entry->mData == nullptr) return std::nullopt;
  switch (entry->mType) {
    case AI_BOOL:
      return *static_cast<const bool*>(entry->mData) ? 1.0 : 0.0;
    case AI_INT32:
      return *static_cast<const int32_t*>(entry->mData);
    case AI_UINT64:
      return static_cast<double>(*static_cast<const uint64_t*>(entry->mData));
    case AI_FLOAT:
      return *static_cast<const float*>(entry->mData);
    case AI_DOUBLE:
      return *static_cast<const double*>(entry->mData);
    default:
      return std::nullopt;
  }
}

std::string MetadataString(const aiScene& scene, const char* key) {
  aiString value;
  if (scene.mMetaData == nullptr || !scene.mMetaData->Get(aiString(key), value)) return "";
  return value.C_Str();
}

// The rotation taking the signed coordinate axis `axis` (0 = X, 1 = Y, 2 = Z) onto +Y.
Eigen::Matrix3d UpToPlusY(int axis, int sign) {
  const double half_pi = std::numbers::pi / 2;
  if (axis == 2) return AxisRotation(Axis::kX, sign > 0 ? -half_pi : half_pi);  // +Z: (x,z,-y)
  if (axis == 0) return AxisRotation(Axis::kZ, sign > 0 ? half_pi : -half_pi);  // +X: (-y,x,z)
  return sign > 0 ? Eigen::Matrix3d::Identity() : AxisRotation(Axis::kX, std::numbers::pi);
}

// The rotation nearest to m (polar decomposition U V^T of m = U S V^T, with det +1).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0) u.col(2) *= -1.0;
  return u * v.transpose();
}

// The scene's nodes in depth-first pre-order (parents before children).
struct NodeTable {
  std::vector<const aiNode*> nodes;
  std::vector<int> parent;
  std::vector<Eigen::Matrix4d> scene_from_node;  // product of the node transforms from the root
  std::unordered_map<std::string, int> index_by_name;  // first node of each name

  explicit NodeTable(const aiNode* root) { Add(root, -1); }

  void Add(const aiNode* node, int parent_index) {
    const int index = static_cast<int>(nodes.size());
    nodes.push_back(node);
    parent.push_back(parent_index);
    const Eigen::Matrix4d local = ToEigen(node->mTransformation);
    scene_from_node.push_back(parent_index < 0 ? local : scene_from_node[parent_index] * local);
    index_by_name.emplace(node->mName.C_Str(), index);
    for (unsigned c = 0; c < node->mNumChildren; ++c)
      if (node->mChildren[c] != nullptr) Add(node->mChildren[c], index);
  }
  int Size() const { return static_cast<int>(nodes.size()); }
};

}  // namespace

bool MeshImportOptions::Check() const {
  return std::isfinite(metres_per_unit) && metres_per_unit >= 0.0;
}

BodyModel ImportMesh(const std::filesystem::path& path, const MeshImportOptions& options) {
  MARKERLESS_CHECK(options.Check(), "invalid mesh import options (metres_per_unit {})",
                   options.metres_per_unit);
  const std::string name = path.string();
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error))
    MARKERLESS_THROW(IoError, "cannot open mesh file '{}': no such file", name);

  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_ANIMATIONS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_CAMERAS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_LIGHTS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, true);
  // An explicit up axis replaces COLLADA's, which Assimp would otherwise apply to the root node.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION,
                           options.up_axis != FileUpAxis::kFromFile);
  // Read without post-processing first, so that a file without meshes is reported as such
  // (Assimp's validation would reject it with a less direct message).
  const aiScene* scene = importer.ReadFile(name, 0);
  if (scene == nullptr)
    throw ParseError(name, 0, fmt::format("Assimp cannot read it: {}", importer.GetErrorString()));
  if (scene->mNumMeshes == 0 || scene->mRootNode == nullptr)
    MARKERLESS_THROW(InvalidInputError, "{} has no mesh", name);
  scene = importer.ApplyPostProcessing(aiProcess_ValidateDataStructure);
  if (scene == nullptr)
    throw ParseError(name, 0, fmt::format("Assimp rejects it: {}", importer.GetErrorString()));
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate);
  if (scene == nullptr)
    throw ParseError(name, 0,
                     fmt::format("Assimp cannot triangulate it: {}", importer.GetErrorString()));

  // world_from_scene = scale * up-axis rotation (see the header comment).
  const std::string source_format = MetadataString(*scene, AI_METADATA_SOURCE_FORMAT);
  const bool is_collada = source_format.find("Collada") != std::string::npos;
  const bool is_fbx = source_format.find("FBX") != std::string::npos;
  Eigen::Matrix3d up_rotation = Eigen::Matrix3d::Identity();
  if (options.up_axis == FileUpAxis::kPlusZ) {
    up_rotation = UpToPlusY(2, 1);
  } else if (options.up_axis == FileUpAxis::kFromFile && is_fbx) {
    const std::optional<double> axis = MetadataNumber(*scene, "UpAxis");
    const std::optional<double> sign = MetadataNumber(*scene, "UpAxisSign");
    if (axis && *axis >= 0 && *axis <= 2)
      up_rotation = UpToPlusY(static_cast<int>(*axis), sign && *sign < 0 ? -1 : 1);
  }
  double scale = 1.0;
  if (options.metres_per_unit > 0.0) {
    scale = options.metres_per_unit;
    if (is_collada) {  // undo the <unit> scale that Assimp put on the root node
      const double applied = std::cbrt(
          std::abs(ToEigen(scene->mRootNode->mTransformation).topLeftCorner<3, 3>().determinant()));
      if (applied > 0.0 && std::isfinite(applied)) scale /= applied;
    }
  } else if (is_fbx) {
    const std::optional<double> cm_per_unit = MetadataNumber(*scene, "UnitScaleFactor");
    if (cm_per_unit && *cm_per_unit > 0.0 && std::isfinite(*cm_per_unit))
      scale = *cm_per_unit / 100.0;
  }
  Eigen::Matrix4d world_from_scene = Eigen::Matrix4d::Identity();
  world_from_scene.topLeftCorner<3, 3>() = scale * up_rotation;

  const NodeTable table(scene->mRootNode);
  const int num_nodes = table.Size();
  auto world_from_node = [&](int node) -> Eigen::Matrix4d {
    return world_from_scene * table.scene_from_node[node];
  };

  // Mesh instances (mesh index, node index) in node order.
  std::vector<std::pair<unsigned, int>> instances;
  for (int n = 0; n < num_nodes; ++n)
    for (unsigned k = 0; k < table.nodes[n]->mNumMeshes; ++k) {
      const unsigned m = table.nodes[n]->mMeshes[k];
      if (m < scene->mNumMeshes && scene->mMeshes[m] != nullptr) instances.emplace_back(m, n);
    }

  // Bones: bind transforms from the offset matrices, world_from_bone = world_from_mesh * offset^-1.
  std::vector<std::optional<Eigen::Matrix4d>> bind_world(num_nodes);
  std::vector<bool> is_bone(num_nodes, false);
  for (const auto& [m, n] : instances) {
    const aiMesh& mesh = *scene->mMeshes[m];
    for (unsigned b = 0; b < mesh.mNumBones; ++b) {
      const aiBone* bone = mesh.mBones[b];
      if (bone == nullptr) continue;
      const auto it = table.index_by_name.find(bone->mName.C_Str());
      if (it == table.index_by_name.end())
        throw ParseError(name, 0,
                         fmt::format("bone '{}' of mesh '{}' has no node", bone->mName.C_Str(),
                                     mesh.mName.C_Str()));
      is_bone[it->second] = true;
      if (!bind_world[it->second])
        bind_world[it->second] = world_from_node(n) * ToEigen(bone->mOffsetMatrix).inverse();
    }
  }

  // Joints: the bones plus the nodes between them and their lowest common ancestor.
  std::vector<int> joint_of_node(num_nodes, -1);
  std::vector<int> joint_nodes;
  {
    std::vector<bool> in_skeleton(num_nodes, false);
    std::optional<std::vector<int>> common;  // root..LCA path
    for (int n = 0; n < num_nodes; ++n) {
      if (!is_bone[n]) continue;
      std::vector<int> path_to_root;
      for (int a = n; a >= 0; a = table.parent[a]) path_to_root.push_back(a);
      std::reverse(path_to_root.begin(), path_to_root.end());
      if (!common) {
        common = path_to_root;
      } else {
        std::size_t k = 0;
        while (k < common->size() && k < path_to_root.size() && (*common)[k] == path_to_root[k])
          ++k;
        common->resize(k);
      }
    }
    if (common && !common->empty()) {
      const int lca = common->back();
      for (int n = 0; n < num_nodes; ++n) {
        if (!is_bone[n]) continue;
        for (int a = n; a >= 0 && !in_skeleton[a]; a = table.parent[a]) {
          in_skeleton[a] = true;
          if (a == lca) break;
        }
      }
      for (int n = 0; n < num_nodes; ++n)
        if (in_skeleton[n]) {
          joint_of_node[n] = static_cast<int>(joint_nodes.size());
          joint_nodes.push_back(n);
        }
    }
  }

  BodyModel body;
  body.name = path.stem().string();
  const int num_joints = static_cast<int>(joint_nodes.size());
  std::vector<Eigen::Matrix4d> joint_bind(num_joints);
  std::vector<Eigen::Matrix3d> joint_rotation(num_joints, Eigen::Matrix3d::Identity());
  std::unordered_set<std::string> used_names;
  try {
    for (int j = 0; j < num_joints; ++j) {
      const int n = joint_nodes[j];
      joint_bind[j] = bind_world[n] ? *bind_world[n] : world_from_node(n);
      if (options.keep_bone_orientations)
        joint_rotation[j] = NearestRotation(joint_bind[j].topLeftCorner<3, 3>());
      Joint joint;
      joint.name = table.nodes[n]->mName.C_Str();
      if (joint.name.empty()) joint.name = fmt::format("joint_{}", j);
      if (used_names.count(joint.name)) joint.name = fmt::format("{}_{}", joint.name, j);
      used_names.insert(joint.name);
      const Eigen::Vector3d position = joint_bind[j].topRightCorner<3, 1>();
      if (j == 0) {
        joint.parent = -1;
        joint.offset_in_parent = position;
        joint.parent_from_joint_rest = joint_rotation[j];
        joint.channels = {DofType::kTx, DofType::kTy, DofType::kTz,
                          DofType::kRx, DofType::kRy, DofType::kRz};
      } else {
        joint.parent = joint_of_node[table.parent[n]];
        const Eigen::Matrix3d& parent_rotation = joint_rotation[joint.parent];
        joint.offset_in_parent = parent_rotation.transpose() *
                                 (position - joint_bind[joint.parent].topRightCorner<3, 1>());
        joint.parent_from_joint_rest = parent_rotation.transpose() * joint_rotation[j];
        joint.channels = {DofType::kRx, DofType::kRy, DofType::kRz};
      }
      joint.rotation_order = EulerOrder::ZYX();
      // A tip node ("_end"): the only child, not a joint, without meshes or children.
      const aiNode* node = table.nodes[n];
      if (node->mNumChildren == 1 && node->mChildren[0] != nullptr) {
        const aiNode* tip = node->mChildren[0];
        const auto it = table.index_by_name.find(tip->mName.C_Str());
        const bool tip_is_joint = it != table.index_by_name.end() && joint_of_node[it->second] >= 0;
        if (!tip_is_joint && tip->mNumMeshes == 0 && tip->mNumChildren == 0) {
          const Eigen::Vector4d tip_in_world = joint_bind[j] * ToEigen(tip->mTransformation).col(3);
          joint.end_site = joint_rotation[j].transpose() * (tip_in_world.head<3>() - position);
        }
      }
      body.skeleton.AddJoint(std::move(joint));
    }
  } catch (const InvalidInputError& e) {
    throw ParseError(name, 0, fmt::format("bad skeleton: {}", e.what()));
  }
  const bool skinned = num_joints > 0;

  // Vertices (world, bind pose), weight rows and triangles of every mesh instance.
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::vector<std::pair<int, float>>> rows;
  std::vector<Eigen::Vector3i> triangles;
  for (const auto& [m, n] : instances) {
    const aiMesh& mesh = *scene->mMeshes[m];
    const int base = static_cast<int>(vertices.size());
    const int nv = static_cast<int>(mesh.mNumVertices);
    if (mesh.mVertices == nullptr || nv == 0) continue;
    const Eigen::Matrix4d transform = world_from_node(n);
    for (int v = 0; v < nv; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      const Eigen::Vector3d world =
          transform.topLeftCorner<3, 3>() * Eigen::Vector3d(p.x, p.y, p.z) +
          transform.topRightCorner<3, 1>();
      if (!world.allFinite())
        throw ParseError(name, 0,
                         fmt::format("vertex {} of mesh '{}' is not finite ({}, {}, {})", v,
                                     mesh.mName.C_Str(), p.x, p.y, p.z));
      vertices.push_back(world.cast<float>());
    }
    if (skinned) {
      rows.resize(vertices.size());
      if (mesh.mNumBones == 0) {  // rigid: the nearest ancestor joint node, else the root joint
        int joint = 0;
        for (int a = n; a >= 0; a = table.parent[a])
          if (joint_of_node[a] >= 0) {
            joint = joint_of_node[a];
            break;
          }
        for (int v = 0; v < nv; ++v) rows[base + v].emplace_back(joint, 1.0f);
      }
      for (unsigned b = 0; b < mesh.mNumBones; ++b) {
        const aiBone* bone = mesh.mBones[b];
        if (bone == nullptr) continue;
        const int joint = joint_of_node[table.index_by_name.at(bone->mName.C_Str())];
        for (unsigned k = 0; k < bone->mNumWeights; ++k) {
          const aiVertexWeight& w = bone->mWeights[k];
          if (w.mVertexId >= mesh.mNumVertices)
            throw ParseError(name, 0,
                             fmt::format("bone '{}' weights vertex {} of the {}-vertex mesh '{}'",
                                         bone->mName.C_Str(), w.mVertexId, nv, mesh.mName.C_Str()));
          if (!std::isfinite(w.mWeight) || w.mWeight < 0.0f)
            throw ParseError(
                name, 0,
                fmt::format("vertex {} of mesh '{}' has weight {} for bone '{}'", w.mVertexId,
                            mesh.mName.C_Str(), w.mWeight, bone->mName.C_Str()));
          if (w.mWeight > 0.0f) rows[base + w.mVertexId].emplace_back(joint, w.mWeight);
        }
      }
      // Canonical rows: sorted by joint, repeated joints summed, normalised to sum 1.
      for (int v = 0; v < nv; ++v) {
        auto& row = rows[base + v];
        std::sort(row.begin(), row.end());
        std::vector<std::pair<int, float>> merged;
        double sum = 0.0;
        for (const auto& [joint, weight] : row) {
          if (!merged.empty() && merged.back().first == joint)
            merged.back().second += weight;
          else
            merged.emplace_back(joint, weight);
          sum += weight;
        }
        if (!(sum > 0.0))
          throw ParseError(
              name, 0,
              fmt::format("vertex {} of mesh '{}' has no skin weight", v, mesh.mName.C_Str()));
        for (auto& entry : merged) entry.second = static_cast<float>(entry.second / sum);
        row = std::move(merged);
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      for (int k = 0; k < 3; ++k)
        if (face.mIndices[k] >= mesh.mNumVertices)
          throw ParseError(name, 0,
                           fmt::format("face {} of mesh '{}' names vertex {} of {}", f,
                                       mesh.mName.C_Str(), face.mIndices[k], nv));
      triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                             base + static_cast<int>(face.mIndices[1]),
                             base + static_cast<int>(face.mIndices[2]));
    }
  }
  if (triangles.empty()) MARKERLESS_THROW(InvalidInputError, "{} has no mesh", name);

  // Weld vertices with equal positions and weights (first use keeps its place).
  std::vector<int> new_index(vertices.size());
  std::vector<int> kept;
  if (options.weld_vertices) {
    std::unordered_map<std::string, int> index_by_key;
    std::string key;
    for (std::size_t v = 0; v < vertices.size(); ++v) {
      key.clear();
      for (int k = 0; k < 3; ++k) {
        const float value = vertices[v][k] + 0.0f;  // -0 -> +0
        key.append(reinterpret_cast<const char*>(&value), sizeof(value));
      }
      if (skinned)
        for (const auto& entry : rows[v])
          key.append(reinterpret_cast<const char*>(&entry), sizeof(entry));
      const auto [it, inserted] = index_by_key.emplace(key, static_cast<int>(kept.size()));
      if (inserted) kept.push_back(static_cast<int>(v));
      new_index[v] = it->second;
    }
  } else {
    for (std::size_t v = 0; v < vertices.size(); ++v) {
      new_index[v] = static_cast<int>(v);
      kept.push_back(static_cast<int>(v));
    }
  }
  // Every vertex of the file is kept, also those no triangle uses.
  SkinMesh& skin = body.skin;
  skin.vertices.reserve(kept.size());
  for (int v : kept) {
    skin.vertices.push_back(vertices[v]);
    if (skinned) skin.weights.AddVertex(rows[v]);
  }
  skin.triangles.reserve(triangles.size());
  for (const Eigen::Vector3i& t : triangles)
    skin.triangles.emplace_back(new_index[t[0]], new_index[t[1]], new_index[t[2]]);

  body.bind_frame = body.skeleton.RestFrame();
  body.layout = AllChannelsLayout(body.skeleton);
  if (skinned) {
    try {
      body.Validate();
    } catch (const InvalidInputError& e) {
      throw ParseError(name, 0, e.what());
    }
  }
  return body;
}

void WriteObj(const std::filesystem::path& path, const std::vector<Eigen::Vector3f>& vertices,
              const std::vector<Eigen::Vector3i>& triangles) {
  const int n = static_cast<int>(vertices.size());
  for (int v = 0; v < n; ++v)
    MARKERLESS_CHECK(vertices[v].allFinite(), "OBJ vertex {} is not finite ({}, {}, {})", v,
                     vertices[v].x(), vertices[v].y(), vertices[v].z());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      MARKERLESS_CHECK(triangles[t][k] >= 0 && triangles[t][k] < n,
                       "OBJ triangle {} names vertex {} of {}", t, triangles[t][k], n);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "# Markerless mesh: " << n << " vertices, " << triangles.size() << " triangles\n";
    std::string line;
    for (const Eigen::Vector3f& v : vertices) {
      line = fmt::format("v {} {} {}\n", v.x(), v.y(), v.z());
      out << line;
    }
    for (const Eigen::Vector3i& t : triangles) {
      line = fmt::format("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
      out << line;
    }
  });
}

}  // namespace markerless
