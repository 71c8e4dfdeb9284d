#include "markerless/io/makehuman.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <set>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "markerless/io/text_reader.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

namespace {

constexpr double kMetresPerDecimetre = 0.1;

// ---------------------------------------------------------------------------------------------
// JSON helpers: every access names the key path in its error.

class JsonFile {
 public:
  explicit JsonFile(const std::filesystem::path& path) : path_(path.string()) {
    const std::string text = ReadFileToString(path);
    try {
      root_ = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& error) {
      // error.byte is the 1-based offset of the offending character.
      const std::size_t end = std::min<std::size_t>(error.byte, text.size());
      const std::size_t line =
          1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + end, '\n'));
      throw ParseError(path_, line, fmt::format("invalid JSON: {}", error.what()));
    } catch (const nlohmann::json::exception& error) {  // e.g. a number that overflows a double
      throw ParseError(path_, 0, fmt::format("invalid JSON: {}", error.what()));
    }
  }

  const nlohmann::json& root() const { return root_; }

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    throw ParseError(path_, 0, fmt::format("'{}': {}", key, message));
  }

  const nlohmann::json& Member(const nlohmann::json& object, const std::string& key,
                               const std::string& key_path) const {
    if (!object.is_object()) Fail(key_path, "expected a JSON object");
    const auto it = object.find(key);
    if (it == object.end()) Fail(key_path + "." + key, "missing key");
    return *it;
  }
  const nlohmann::json* OptionalMember(const nlohmann::json& object, const std::string& key) const {
    const auto it = object.find(key);
    return it == object.end() || it->is_null() ? nullptr : &*it;
  }
  std::string String(const nlohmann::json& value, const std::string& key_path) const {
    if (!value.is_string()) Fail(key_path, fmt::format("expected a string, found {}", Dump(value)));
    return value.get<std::string>();
  }
  double Number(const nlohmann::json& value, const std::string& key_path) const {
    if (!value.is_number()) Fail(key_path, fmt::format("expected a number, found {}", Dump(value)));
    const double number = value.get<double>();
    if (!std::isfinite(number)) Fail(key_path, fmt::format("'{}' is not finite", number));
    return number;
  }
  int Index(const nlohmann::json& value, const std::string& key_path) const {
    if (!value.is_number_integer())
      Fail(key_path, fmt::format("expected a vertex index, found {}", Dump(value)));
    const auto number = value.get<std::int64_t>();
    if (number < 0 || number > std::numeric_limits<int>::max())
      Fail(key_path, fmt::format("vertex index {} out of range", number));
    return static_cast<int>(number);
  }
  std::vector<std::string> StringList(const nlohmann::json* value,
                                      const std::string& key_path) const {
    std::vector<std::string> list;
    if (!value) return list;
    if (!value->is_array()) Fail(key_path, "expected a list of names");
    for (std::size_t i = 0; i < value->size(); ++i)
      list.push_back(String((*value)[i], fmt::format("{}[{}]", key_path, i)));
    return list;
  }

 private:
  static std::string Dump(const nlohmann::json& value) {
    std::string text = value.dump();
    if (text.size() > 40) text = text.substr(0, 40) + "...";
    return text;
  }

  std::string path_;
  nlohmann::json root_;
};

// Parses "12/5/3" (or "12") -> 0-based vertex index; resolves negative indices.
int ObjVertexIndex(const TextReader& reader, const std::string& token, int num_vertices) {
  const std::size_t slash = token.find('/');
  const std::string_view text(token.data(), slash == std::string::npos ? token.size() : slash);
  long value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || value == 0)
    reader.Fail(fmt::format("bad face vertex '{}'", token));
  const long index = value > 0 ? value - 1 : num_vertices + value;
  if (index < 0 || index >= num_vertices)
    reader.Fail(fmt::format("face vertex '{}' is outside the {} vertices read so far", token,
                            num_vertices));
  return static_cast<int>(index);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// OBJ

std::optional<int> ObjMesh::FindGroup(const std::string& name) const {
  for (int g = 0; g < static_cast<int>(groups.size()); ++g)
    if (groups[g] == name) return g;
  return std::nullopt;
}

ObjMesh ReadObj(const std::filesystem::path& path) {
  TextReader reader(ReadFileToString(path), path.string());
  ObjMesh mesh;
  int group = -1;
  std::unordered_map<std::string, int> group_index;
  while (reader.NextLine("#")) {
    const std::string& keyword = reader.token(0);
    if (keyword == "v") {
      reader.ExpectTokens(4, "vertex 'v x y z'");
      mesh.vertices.emplace_back(reader.Number(1), reader.Number(2), reader.Number(3));
    } else if (keyword == "f") {
      reader.ExpectTokens(4, "face 'f v1 v2 v3 ...'");
      ObjMesh::Face face;
      face.group = group;
      const int n = static_cast<int>(mesh.vertices.size());
      for (std::size_t i = 1; i < reader.NumTokens(); ++i)
        face.vertices.push_back(ObjVertexIndex(reader, reader.token(i), n));
      mesh.faces.push_back(std::move(face));
    } else if (keyword == "g") {
      // "g a b" names several groups; the first names the face set here.
      const std::string name = reader.NumTokens() > 1 ? reader.token(1) : std::string("default");
      const auto [it, inserted] = group_index.emplace(name, static_cast<int>(mesh.groups.size()));
      if (inserted) mesh.groups.push_back(name);
      group = it->second;
    }
    // vt, vn, s, o, usemtl, mtllib: not needed.
  }
  return mesh;
}

std::vector<Eigen::Vector3i> TriangulateObjFaces(const ObjMesh& mesh, int group) {
  std::vector<Eigen::Vector3i> triangles;
  for (const ObjMesh::Face& face : mesh.faces) {
    if (group >= 0 && face.group != group) continue;
    for (std::size_t k = 1; k + 1 < face.vertices.size(); ++k)
      triangles.emplace_back(face.vertices[0], face.vertices[k], face.vertices[k + 1]);
  }
  return triangles;
}

MakeHumanBaseMesh ReadMakeHumanBaseMesh(const std::filesystem::path& path) {
  ObjMesh obj = ReadObj(path);
  const std::optional<int> body = obj.FindGroup("body");
  if (!body) {
    throw ParseError(path.string(), 0,
                     fmt::format("no \"body\" group (found {} groups{}): not a MakeHuman base mesh",
                                 obj.groups.size(),
                                 obj.groups.empty() ? "" : ", first '" + obj.groups[0] + "'"));
  }
  MakeHumanBaseMesh base;
  std::vector<Eigen::Vector3i> triangles = TriangulateObjFaces(obj, *body);
  if (triangles.empty()) throw ParseError(path.string(), 0, "the \"body\" group has no faces");
  // Skin vertices: the used ones in increasing base index.
  std::vector<int> skin_index(obj.vertices.size(), -1);
  for (const Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) skin_index[t[k]] = 0;
  for (int v = 0; v < static_cast<int>(obj.vertices.size()); ++v) {
    if (skin_index[v] < 0) continue;
    skin_index[v] = static_cast<int>(base.body_vertex_ids.size());
    base.body_vertex_ids.push_back(v);
  }
  for (Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) t[k] = skin_index[t[k]];
  // The file's quads are counter-clockwise seen from outside (checked in makehuman_test by the
  // signed volume and edge pairing), so the fan keeps the outward winding.
  base.body_triangles = std::move(triangles);
  base.all_vertices = std::move(obj.vertices);
  return base;
}

// ---------------------------------------------------------------------------------------------
// Rigs and weights

std::optional<int> MakeHumanRig::FindBone(const std::string& bone_name) const {
  for (int b = 0; b < static_cast<int>(bones.size()); ++b)
    if (bones[b].name == bone_name) return b;
  return std::nullopt;
}

Eigen::Vector3d MakeHumanRig::JointPosition(const std::string& joint,
                                            const std::vector<Eigen::Vector3d>& base_vertices) const {
  const auto it = joints.find(joint);
  MARKERLESS_CHECK(it != joints.end(), "rig '{}' has no joint '{}'", name, joint);
  MARKERLESS_CHECK(!it->second.empty(), "rig '{}': joint '{}' lists no vertices", name, joint);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int v : it->second) {
    MARKERLESS_CHECK(v >= 0 && v < static_cast<int>(base_vertices.size()),
                     "rig '{}': joint '{}' names vertex {} of a {}-vertex base mesh", name, joint,
                     v, base_vertices.size());
    sum += base_vertices[v];
  }
  return sum / static_cast<double>(it->second.size());
}

MakeHumanRig ReadMakeHumanRig(const std::filesystem::path& path) {
  const JsonFile file(path);
  const nlohmann::json& root = file.root();
  if (!root.is_object()) file.Fail("(top level)", "expected a JSON object");
  MakeHumanRig rig;
  if (const nlohmann::json* name = file.OptionalMember(root, "name"))
    rig.name = file.String(*name, "name");
  if (const nlohmann::json* weights = file.OptionalMember(root, "weights_file"))
    rig.weights_file = file.String(*weights, "weights_file");

  const nlohmann::json& joints = file.Member(root, "joints", "");
  if (!joints.is_object()) file.Fail("joints", "expected an object {joint: [vertex ids]}");
  for (const auto& [joint_name, ids] : joints.items()) {
    const std::string key = "joints." + joint_name;
    if (!ids.is_array() || ids.empty()) file.Fail(key, "expected a non-empty list of vertex ids");
    std::vector<int>& list = rig.joints[joint_name];
    for (std::size_t i = 0; i < ids.size(); ++i)
      list.push_back(file.Index(ids[i], fmt::format("{}[{}]", key, i)));
  }

  const nlohmann::json& bones = file.Member(root, "bones", "");
  if (!bones.is_object() || bones.empty()) file.Fail("bones", "expected a non-empty object");
  std::vector<MakeHumanBone> unordered;
  for (const auto& [bone_name, value] : bones.items()) {
    const std::string key = "bones." + bone_name;
    if (!value.is_object()) file.Fail(key, "expected an object");
    MakeHumanBone bone;
    bone.name = bone_name;
    bone.head_joint = file.String(file.Member(value, "head", key), key + ".head");
    bone.tail_joint = file.String(file.Member(value, "tail", key), key + ".tail");
    for (const std::string* joint : {&bone.head_joint, &bone.tail_joint})
      if (!rig.joints.count(*joint))
        file.Fail(key, fmt::format("joint '{}' is not in the \"joints\" table", *joint));
    if (const nlohmann::json* parent = file.OptionalMember(value, "parent"))
      bone.parent = file.String(*parent, key + ".parent");
    if (const nlohmann::json* roll = file.OptionalMember(value, "roll"))
      bone.roll = file.Number(*roll, key + ".roll");
    bone.reference = file.StringList(file.OptionalMember(value, "reference"), key + ".reference");
    bone.weights_reference =
        file.StringList(file.OptionalMember(value, "weights_reference"), key + ".weights_reference");
    unordered.push_back(std::move(bone));
  }

  // Order parents before children (depth-first from the roots, file order among siblings).
  std::unordered_map<std::string, int> index_by_name;
  for (int b = 0; b < static_cast<int>(unordered.size()); ++b) index_by_name[unordered[b].name] = b;
  std::vector<std::vector<int>> children(unordered.size());
  std::vector<int> roots;
  for (int b = 0; b < static_cast<int>(unordered.size()); ++b) {
    const MakeHumanBone& bone = unordered[b];
    if (bone.parent.empty()) {
      roots.push_back(b);
      continue;
    }
    const auto it = index_by_name.find(bone.parent);
    if (it == index_by_name.end())
      file.Fail("bones." + bone.name + ".parent", fmt::format("unknown bone '{}'", bone.parent));
    children[it->second].push_back(b);
  }
  if (roots.size() != 1)
    file.Fail("bones", fmt::format("expected exactly one bone without parent, found {}", roots.size()));
  std::vector<int> stack = {roots[0]};
  while (!stack.empty()) {
    const int b = stack.back();
    stack.pop_back();
    rig.bones.push_back(unordered[b]);
    for (auto it = children[b].rbegin(); it != children[b].rend(); ++it) stack.push_back(*it);
  }
  if (rig.bones.size() != unordered.size())
    file.Fail("bones", fmt::format("{} bones are not reachable from the root '{}' (a parent cycle)",
                                   unordered.size() - rig.bones.size(), unordered[roots[0]].name));
  return rig;
}

MakeHumanWeights ReadMakeHumanWeights(const std::filesystem::path& path) {
  const JsonFile file(path);
  if (!file.root().is_object()) file.Fail("(top level)", "expected a JSON object");
  const nlohmann::json& weights = file.Member(file.root(), "weights", "");
  if (!weights.is_object()) file.Fail("weights", "expected an object {bone: [[vertex, w], ...]}");
  MakeHumanWeights result;
  for (const auto& [bone, list] : weights.items()) {
    const std::string key = "weights." + bone;
    if (!list.is_array()) file.Fail(key, "expected a list of [vertex, weight] pairs");
    auto& entries = result[bone];
    entries.reserve(list.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string item = fmt::format("{}[{}]", key, i);
      if (!list[i].is_array() || list[i].size() != 2) file.Fail(item, "expected [vertex, weight]");
      const int vertex = file.Index(list[i][0], item);
      const double weight = file.Number(list[i][1], item);
      if (weight < 0.0) file.Fail(item, fmt::format("negative weight {}", weight));
      entries.emplace_back(vertex, weight);
    }
  }
  return result;
}

SkinWeights RigVertexWeights(const MakeHumanRig& rig, const MakeHumanRig& default_rig,
                             const MakeHumanWeights& default_weights, int num_vertices) {
  MARKERLESS_CHECK(!rig.bones.empty(), "rig '{}' has no bones", rig.name);
  // Default bone -> the rig bones taking its weights (each gets an equal share).
  std::map<std::string, std::vector<int>> takers;
  for (int b = 0; b < static_cast<int>(rig.bones.size()); ++b) {
    const MakeHumanBone& bone = rig.bones[b];
    std::vector<std::string> sources =
        !bone.weights_reference.empty() ? bone.weights_reference : bone.reference;
    if (sources.empty() && default_weights.count(bone.name)) sources = {bone.name};
    // Lists may repeat a name (cmu_mb LThumb names finger1-2.L twice): count it once.
    const std::set<std::string> unique(sources.begin(), sources.end());
    for (const std::string& source : unique) takers[source].push_back(b);
  }
  // Unnamed default bones: the takers of the nearest named ancestor, else the rig's root.
  auto resolve = [&](const std::string& default_bone) -> std::vector<int> {
    std::string current = default_bone;
    for (int depth = 0; depth <= static_cast<int>(default_rig.bones.size()); ++depth) {
      const auto it = takers.find(current);
      if (it != takers.end()) return it->second;
      const std::optional<int> index = default_rig.FindBone(current);
      if (!index || default_rig.bones[*index].parent.empty()) break;
      current = default_rig.bones[*index].parent;
    }
    return {0};
  };
  std::vector<std::vector<std::pair<int, float>>> rows(num_vertices);
  for (const auto& [default_bone, entries] : default_weights) {
    const std::vector<int> bones = resolve(default_bone);
    const double share = 1.0 / static_cast<double>(bones.size());
    for (const auto& [vertex, weight] : entries) {
      MARKERLESS_CHECK(vertex >= 0 && vertex < num_vertices,
                       "weights of bone '{}' name vertex {} of a {}-vertex mesh", default_bone,
                       vertex, num_vertices);
      for (int bone : bones) {
        auto& row = rows[vertex];
        auto it = std::find_if(row.begin(), row.end(), [&](const auto& e) { return e.first == bone; });
        if (it == row.end())
          row.emplace_back(bone, static_cast<float>(weight * share));
        else
          it->second += static_cast<float>(weight * share);
      }
    }
  }
  SkinWeights weights;
  weights.offsets.reserve(num_vertices + 1);
  for (auto& row : rows) {
    std::sort(row.begin(), row.end());
    weights.AddVertex(row);
  }
  return weights;
}

// ---------------------------------------------------------------------------------------------
// Proxies

MakeHumanProxy ReadMakeHumanProxy(const std::filesystem::path& path) {
  TextReader reader(ReadFileToString(path), path.string());
  MakeHumanProxy proxy;
  bool in_verts = false;
  auto is_integer = [](const std::string& token) {
    int value = 0;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    return error == std::errc() && end == token.data() + token.size();
  };
  auto vertex_id = [&](std::size_t i) {
    const int id = reader.Integer(i);
    if (id < 0) reader.Fail(fmt::format("value {}: negative vertex index {}", i + 1, id));
    return id;
  };
  while (reader.NextLine("#")) {
    const std::string& keyword = reader.token(0);
    if (in_verts && is_integer(keyword)) {
      MakeHumanProxy::VertexRef ref;
      if (reader.NumTokens() == 1) {
        ref.base_vertex = {vertex_id(0), vertex_id(0), vertex_id(0)};
        ref.weight = {1.0, 0.0, 0.0};
      } else if (reader.NumTokens() == 9) {
        for (int k = 0; k < 3; ++k) {
          ref.base_vertex[k] = vertex_id(k);
          ref.weight[k] = reader.Number(3 + k);
          ref.offset[k] = reader.Number(6 + k);
        }
      } else {
        reader.Fail(fmt::format("proxy vertex {}: expected 1 or 9 values (3 ids, 3 weights, "
                                "3 offsets), found {}",
                                proxy.vertices.size(), reader.NumTokens()));
      }
      proxy.vertices.push_back(ref);
      continue;
    }
    in_verts = false;
    if (keyword == "verts") {
      in_verts = true;
    } else if (keyword == "name") {
      reader.ExpectTokens(2, "name");
      proxy.name = reader.token(1);
    } else if (keyword == "obj_file") {
      reader.ExpectTokens(2, "obj_file");
      proxy.obj_file = reader.token(1);
    } else if (keyword == "x_scale" || keyword == "y_scale" || keyword == "z_scale") {
      reader.ExpectTokens(4, keyword + " 'vertex vertex denominator'");
      MakeHumanProxy::ScaleRef scale{vertex_id(1), vertex_id(2), reader.Number(3)};
      if (!(scale.denominator > 0.0))
        reader.Fail(fmt::format("{}: denominator {} must be positive", keyword, scale.denominator));
      proxy.scale[keyword[0] - 'x'] = scale;
    } else if (is_integer(keyword)) {
      reader.Fail(fmt::format("vertex line '{}' outside a \"verts\" section", reader.line()));
    }
    // uuid, basemesh, tag, description, z_depth, material, ...: not needed.
  }
  if (proxy.vertices.empty()) throw ParseError(path.string(), 0, "no \"verts\" lines");
  if (proxy.obj_file.empty()) throw ParseError(path.string(), 0, "no \"obj_file\" line");
  return proxy;
}

std::vector<Eigen::Vector3d> ProxyVertexPositions(const MakeHumanProxy& proxy,
                                                  const std::vector<Eigen::Vector3d>& base_vertices) {
  const int n = static_cast<int>(base_vertices.size());
  auto check = [&](int v) {
    MARKERLESS_CHECK(v >= 0 && v < n, "proxy '{}' names base vertex {} of {}", proxy.name, v, n);
  };
  // s_axis = |b[a] - b[b]|_axis / den.
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  for (int axis = 0; axis < 3; ++axis) {
    if (!proxy.scale[axis]) continue;
    const MakeHumanProxy::ScaleRef& s = *proxy.scale[axis];
    check(s.vertex_a);
    check(s.vertex_b);
    scale[axis] =
        std::abs(base_vertices[s.vertex_a][axis] - base_vertices[s.vertex_b][axis]) / s.denominator;
  }
  std::vector<Eigen::Vector3d> positions;
  positions.reserve(proxy.vertices.size());
  for (const MakeHumanProxy::VertexRef& ref : proxy.vertices) {
    Eigen::Vector3d p = scale.cwiseProduct(ref.offset);
    for (int k = 0; k < 3; ++k) {
      check(ref.base_vertex[k]);
      p += ref.weight[k] * base_vertices[ref.base_vertex[k]];
    }
    positions.push_back(p);
  }
  return positions;
}

// ---------------------------------------------------------------------------------------------
// The body model

namespace {

Skeleton SkeletonFromRig(const MakeHumanRig& rig, const std::vector<Eigen::Vector3d>& base_vertices) {
  Skeleton skeleton;
  std::vector<Eigen::Vector3d> heads;
  std::vector<bool> has_children(rig.bones.size(), false);
  for (const MakeHumanBone& bone : rig.bones)
    if (!bone.parent.empty()) has_children[*rig.FindBone(bone.parent)] = true;
  for (int b = 0; b < static_cast<int>(rig.bones.size()); ++b) {
    const MakeHumanBone& bone = rig.bones[b];
    const Eigen::Vector3d head = kMetresPerDecimetre * rig.JointPosition(bone.head_joint, base_vertices);
    const Eigen::Vector3d tail = kMetresPerDecimetre * rig.JointPosition(bone.tail_joint, base_vertices);
    heads.push_back(head);
    Joint joint;
    joint.name = bone.name;
    joint.rotation_order = EulerOrder::ZYX();
    using D = DofType;
    if (bone.parent.empty()) {
      joint.parent = -1;
      joint.offset_in_parent = head;
      joint.channels = {D::kTx, D::kTy, D::kTz, D::kRx, D::kRy, D::kRz};
    } else {
      // Bones are parents-first, so bone index == joint index.
      joint.parent = *rig.FindBone(bone.parent);
      joint.offset_in_parent = head - heads[joint.parent];
      joint.channels = {D::kRx, D::kRy, D::kRz};
    }
    if (!has_children[b]) joint.end_site = tail - head;  // identity rest: joint frame = world axes
    skeleton.AddJoint(std::move(joint));
  }
  return skeleton;
}

}  // namespace

BodyModel LoadMakeHumanBody(const MakeHumanBodyOptions& options) {
  const std::filesystem::path& dir = options.data_dir;
  MARKERLESS_CHECK(!options.rig.empty(), "MakeHuman rig name is empty");
  MARKERLESS_CHECK(options.max_influences >= 0, "max_influences {} < 0", options.max_influences);
  const MakeHumanBaseMesh base = ReadMakeHumanBaseMesh(dir / "base.obj");
  const MakeHumanRig rig = ReadMakeHumanRig(dir / "rigs" / (options.rig + ".mhskel"));
  const bool is_default = options.rig == "default";
  const MakeHumanRig default_rig =
      is_default ? MakeHumanRig{} : ReadMakeHumanRig(dir / "rigs" / "default.mhskel");
  const MakeHumanRig& weights_rig = is_default ? rig : default_rig;
  const std::string weights_file =
      weights_rig.weights_file.empty() ? std::string("default_weights.mhw") : weights_rig.weights_file;
  const MakeHumanWeights default_weights = ReadMakeHumanWeights(dir / "rigs" / weights_file);
  const int num_base = static_cast<int>(base.all_vertices.size());
  const SkinWeights base_weights = RigVertexWeights(rig, weights_rig, default_weights, num_base);

  BodyModel model;
  model.name = "makehuman_" + options.rig + (options.proxy.empty() ? "" : "_" + options.proxy);
  model.skeleton = SkeletonFromRig(rig, base.all_vertices);
  model.bind_frame = model.skeleton.RestFrame();
  model.layout = AllChannelsLayout(model.skeleton);

  // Normalised weights of one base vertex, accumulated into `row` scaled by `scale`.
  auto add_base_row = [&](int v, double scale, std::vector<std::pair<int, double>>* row) {
    double sum = 0.0;
    for (int k = base_weights.offsets[v]; k < base_weights.offsets[v + 1]; ++k)
      sum += base_weights.weights[k];
    if (sum <= 0.0) return;
    for (int k = base_weights.offsets[v]; k < base_weights.offsets[v + 1]; ++k) {
      const int joint = base_weights.joints[k];
      const double w = scale * base_weights.weights[k] / sum;
      auto it = std::find_if(row->begin(), row->end(), [&](const auto& e) { return e.first == joint; });
      if (it == row->end())
        row->emplace_back(joint, w);
      else
        it->second += w;
    }
  };
  auto add_row = [&](std::vector<std::pair<int, double>>& row, int skin_vertex) {
    std::vector<std::pair<int, float>> kept;
    for (const auto& [joint, w] : row)
      if (w > 0.0) kept.emplace_back(joint, static_cast<float>(w));
    if (kept.empty())
      MARKERLESS_THROW(InvalidInputError, "MakeHuman body '{}': skin vertex {} gets no skin weight",
                       model.name, skin_vertex);
    std::sort(kept.begin(), kept.end());
    model.skin.weights.AddVertex(kept);
  };

  std::vector<std::pair<int, double>> row;
  if (options.proxy.empty()) {
    for (int i = 0; i < static_cast<int>(base.body_vertex_ids.size()); ++i) {
      const int v = base.body_vertex_ids[i];
      model.skin.vertices.push_back((kMetresPerDecimetre * base.all_vertices[v]).cast<float>());
      row.clear();
      add_base_row(v, 1.0, &row);
      add_row(row, i);
    }
    model.skin.triangles = base.body_triangles;
  } else {
    const std::filesystem::path proxy_path = dir / "proxymeshes" / (options.proxy + ".proxy");
    const MakeHumanProxy proxy = ReadMakeHumanProxy(proxy_path);
    const std::filesystem::path obj_path = proxy_path.parent_path() / proxy.obj_file;
    const ObjMesh obj = ReadObj(obj_path);
    if (obj.vertices.size() != proxy.vertices.size()) {
      throw ParseError(obj_path.string(), 0,
                       fmt::format("{} vertices, but its proxy file {} maps {}", obj.vertices.size(),
                                   proxy_path.string(), proxy.vertices.size()));
    }
    for (const MakeHumanProxy::VertexRef& ref : proxy.vertices)
      for (int k = 0; k < 3; ++k)
        if (ref.base_vertex[k] >= num_base)
          throw ParseError(proxy_path.string(), 0,
                           fmt::format("proxy vertex {} names base vertex {} of {}",
                                       model.skin.vertices.size(), ref.base_vertex[k], num_base));
    for (const Eigen::Vector3d& p : ProxyVertexPositions(proxy, base.all_vertices))
      model.skin.vertices.push_back((kMetresPerDecimetre * p).cast<float>());
    // Weights: the same (possibly extrapolating) blend of the base rows; negative blends are
    // clipped before normalising.
    for (int i = 0; i < static_cast<int>(proxy.vertices.size()); ++i) {
      const MakeHumanProxy::VertexRef& ref = proxy.vertices[i];
      row.clear();
      for (int k = 0; k < 3; ++k)
        if (ref.weight[k] != 0.0) add_base_row(ref.base_vertex[k], ref.weight[k], &row);
      add_row(row, i);
    }
    model.skin.triangles = TriangulateObjFaces(obj);
  }
  model.skin.weights.Normalize();
  if (options.max_influences > 0) {
    model.skin.weights.Prune(options.max_influences);
    model.skin.weights.Normalize();
  }
  model.Validate();
  return model;
}

}  // namespace markerless
