#include "markerless/io/body_file.h"

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/mesh_normals.h"
#include "markerless/io/mesh_io.h"
#include "markerless/util/error.h"
#include "markerless/util/base64.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

namespace {

static_assert(std::endian::native == std::endian::little, "glTF buffers are little-endian");

using Json = nlohmann::json;

constexpr const char* kExtrasKey = "markerless_body";
constexpr uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr int kFloat = 5126, kUnsignedInt = 5125, kUnsignedShort = 5123, kUnsignedByte = 5121;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr int kTriangles = 4;
constexpr uint64_t kMaxCount = uint64_t{1} << 31;


// ---------------------------------------------------------------------------------------------
// Writing.

template <typename T>
void AppendPod(std::string* out, const T& value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

Json LimitsToJson(const ChannelLimits& limits) {
  Json pair = Json::array();
  pair.push_back(std::isinf(limits.lower) ? Json(nullptr) : Json(limits.lower));
  pair.push_back(std::isinf(limits.upper) ? Json(nullptr) : Json(limits.upper));
  return pair;
}

Json VectorToJson(const Eigen::Ref<const Eigen::VectorXd>& v) {
  Json array = Json::array();
  for (int i = 0; i < v.size(); ++i) array.push_back(v[i]);
  return array;
}

Json ExtrasJson(const BodyModel& body) {
  Json extras;
  extras["format"] = kExtrasKey;
  extras["version"] = kBodyFileVersion;
  extras["name"] = body.name;
  Json joints = Json::array();
  for (const Joint& joint : body.skeleton.joints()) {
    Json j;
    j["name"] = joint.name;
    j["parent"] = joint.parent;
    j["offset"] = VectorToJson(joint.offset_in_parent);
    Json rest = Json::array();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rest.push_back(joint.parent_from_joint_rest(r, c));
    j["rest_rotation"] = rest;  // row-major
    Json channels = Json::array();
    for (DofType type : joint.channels) channels.push_back(DofTypeName(type));
    j["channels"] = channels;
    Json limits = Json::array();
    for (const ChannelLimits& l : joint.limits) limits.push_back(LimitsToJson(l));
    j["limits"] = limits;
    j["rotation_order"] = joint.rotation_order.ToString();
    if (joint.end_site) j["end_site"] = VectorToJson(*joint.end_site);
    joints.push_back(j);
  }
  extras["joints"] = joints;
  extras["bind_frame"] = VectorToJson(body.bind_frame);
  Json dofs = Json::array();
  for (const StateDof& dof : body.layout.dofs) {
    Json d;
    d["name"] = dof.name;
    d["joint"] = dof.joint;
    d["frame_index"] = dof.frame_index;
    d["limits"] = LimitsToJson(dof.limits);
    dofs.push_back(d);
  }
  extras["layout"] = {{"dofs", dofs}, {"base_frame", VectorToJson(body.layout.base_frame)}};
  extras["num_vertices"] = body.skin.NumVertices();
  extras["num_triangles"] = body.skin.NumTriangles();
  return extras;
}

// Builds the glTF document and its binary buffer; with an animation (already validated), also the
// world node, the evaluation-point nodes and the animation.
void BuildGltf(const BodyModel& body, const BodyAnimation* animation, Json* doc, std::string* bin) {
  const Skeleton& skeleton = body.skeleton;
  const SkinMesh& skin = body.skin;
  const int num_joints = skeleton.NumJoints();
  const int num_vertices = skin.NumVertices();
  MARKERLESS_CHECK(num_joints <= 65535,
                   "body '{}' has {} joints; glTF JOINTS_n holds at most 65535", body.name,
                   num_joints);

  Json buffer_views = Json::array();
  Json accessors = Json::array();
  // Appends a buffer view holding `bytes` and an accessor over it; returns the accessor index.
  auto add_accessor = [&](const std::string& bytes, int component_type, const char* type, int count,
                          int target, Json extra = Json::object()) {
    while (bin->size() % 4 != 0) bin->push_back('\0');
    Json view = {{"buffer", 0}, {"byteOffset", bin->size()}, {"byteLength", bytes.size()}};
    if (target != 0) view["target"] = target;
    bin->append(bytes);
    buffer_views.push_back(view);
    Json accessor = {{"bufferView", buffer_views.size() - 1},
                     {"componentType", component_type},
                     {"count", count},
                     {"type", type}};
    accessor.update(extra);
    accessors.push_back(accessor);
    return static_cast<int>(accessors.size()) - 1;
  };

  // Positions and area-weighted normals: n_v = normalise(sum over triangles at v of (b-a)x(c-a)).
  std::string positions, normals_bytes;
  Eigen::Vector3f lower = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f upper = -lower;
  const std::vector<Eigen::Vector3d> normals =
      AreaWeightedVertexNormalSums(skin.vertices, skin.triangles);
  for (int v = 0; v < num_vertices; ++v) {
    const Eigen::Vector3f& p = skin.vertices[v];
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
    for (int k = 0; k < 3; ++k) AppendPod(&positions, p[k]);
    const double norm = normals[v].norm();
    const Eigen::Vector3f n =
        norm > 0.0 ? (normals[v] / norm).cast<float>() : Eigen::Vector3f(0.0f, 1.0f, 0.0f);
    for (int k = 0; k < 3; ++k) AppendPod(&normals_bytes, n[k]);
  }
  Json attributes;
  Json bounds = Json::object();
  if (num_vertices > 0)
    bounds = {{"min", {lower.x(), lower.y(), lower.z()}},
              {"max", {upper.x(), upper.y(), upper.z()}}};
  attributes["POSITION"] =
      add_accessor(positions, kFloat, "VEC3", num_vertices, kArrayBuffer, bounds);
  attributes["NORMAL"] = add_accessor(normals_bytes, kFloat, "VEC3", num_vertices, kArrayBuffer);

  // Joint / weight sets, 4 influences each.
  const SkinWeights& weights = skin.weights;
  int max_influences = 1;
  for (int v = 0; v < num_vertices; ++v)
    max_influences = std::max(max_influences, weights.offsets[v + 1] - weights.offsets[v]);
  const int num_sets = (max_influences + 3) / 4;
  for (int s = 0; s < num_sets; ++s) {
    std::string joint_bytes, weight_bytes;
    for (int v = 0; v < num_vertices; ++v) {
      for (int slot = 0; slot < 4; ++slot) {
        const int k = weights.offsets[v] + 4 * s + slot;
        const bool used = k < weights.offsets[v + 1];
        AppendPod(&joint_bytes, static_cast<uint16_t>(used ? weights.joints[k] : 0));
        AppendPod(&weight_bytes, used ? weights.weights[k] : 0.0f);
      }
    }
    attributes[fmt::format("JOINTS_{}", s)] =
        add_accessor(joint_bytes, kUnsignedShort, "VEC4", num_vertices, kArrayBuffer);
    attributes[fmt::format("WEIGHTS_{}", s)] =
        add_accessor(weight_bytes, kFloat, "VEC4", num_vertices, kArrayBuffer);
  }
  std::string index_bytes;
  for (const Eigen::Vector3i& t : skin.triangles)
    for (int k = 0; k < 3; ++k) AppendPod(&index_bytes, static_cast<uint32_t>(t[k]));
  const int indices = add_accessor(index_bytes, kUnsignedInt, "SCALAR", 3 * skin.NumTriangles(),
                                   kElementArrayBuffer);

  // Joint nodes at the bind frame, end-site nodes, inverse bind matrices.
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, body.bind_frame, &world_from_joint);
  Json nodes = Json::array();
  for (int j = 0; j < num_joints; ++j) {
    const Joint& joint = skeleton.joint(j);
    const Eigen::Isometry3d parent_from_joint =
        ParentFromJoint(joint, body.bind_frame.data() + skeleton.ChannelOffset(j));
    const Eigen::Quaterniond q(parent_from_joint.linear());
    const Eigen::Vector3d t = parent_from_joint.translation();
    nodes.push_back({{"name", joint.name},
                     {"translation", {t.x(), t.y(), t.z()}},
                     {"rotation", {q.x(), q.y(), q.z(), q.w()}}});
  }
  for (int j = 0; j < num_joints; ++j) {
    Json children = Json::array();
    for (int child : skeleton.Children(j)) children.push_back(child);
    const auto& end_site = skeleton.joint(j).end_site;
    if (end_site) {
      children.push_back(nodes.size());
      nodes.push_back({{"name", skeleton.joint(j).name + "_end"},
                       {"translation", {end_site->x(), end_site->y(), end_site->z()}}});
    }
    if (!children.empty()) nodes[j]["children"] = children;
  }
  std::string matrices;
  for (int j = 0; j < num_joints; ++j) {
    const Eigen::Matrix4d joint_from_world = world_from_joint[j].inverse().matrix();
    for (int c = 0; c < 4; ++c)  // column-major
      for (int r = 0; r < 4; ++r) AppendPod(&matrices, static_cast<float>(joint_from_world(r, c)));
  }
  const int inverse_binds = add_accessor(matrices, kFloat, "MAT4", num_joints, 0);
  const std::string mesh_name = body.name.empty() ? std::string("body") : body.name;
  const int mesh_node = static_cast<int>(nodes.size());
  nodes.push_back({{"name", mesh_name + "_mesh"}, {"mesh", 0}, {"skin", 0}});
  Json scene_nodes = num_joints > 0 ? Json({0, mesh_node}) : Json({mesh_node});
  Json animations = Json::array();
  if (animation != nullptr) {
    if (animation->evaluation_points) {
      const EvalJointSet points = MakeEvalJointSet(skeleton);
      for (int i = 0; i < kNumEvalJoints; ++i) {
        const Eigen::Vector3d& p = points.point_in_joint[i];
        Json& parent = nodes[points.joint[i]];
        if (!parent.contains("children")) parent["children"] = Json::array();
        parent["children"].push_back(nodes.size());
        nodes.push_back({{"name", fmt::format("eval_{}", EvalJointName(static_cast<EvalJoint>(i)))},
                         {"translation", {p.x(), p.y(), p.z()}}});
      }
    }
    const Eigen::Quaterniond world_rotation(animation->file_from_world);
    Json roots = Json::array();
    for (int j = 0; j < num_joints; ++j)
      if (skeleton.joint(j).parent < 0) roots.push_back(j);
    const int world_node = static_cast<int>(nodes.size());
    nodes.push_back({{"name", "world"},
                     {"rotation", {world_rotation.x(), world_rotation.y(), world_rotation.z(),
                                   world_rotation.w()}},
                     {"children", roots}});
    scene_nodes = Json({world_node, mesh_node});

    const int num_samples = static_cast<int>(animation->frames.size());
    std::string times;
    for (int k = 0; k < num_samples; ++k)
      AppendPod(&times, static_cast<float>(k / animation->frame_rate_hz));
    const float last_time = static_cast<float>((num_samples - 1) / animation->frame_rate_hz);
    const int time_accessor = add_accessor(times, kFloat, "SCALAR", num_samples, 0,
                                           {{"min", {0.0}}, {"max", {last_time}}});
    Json samplers = Json::array();
    Json channels = Json::array();
    auto add_channel = [&](int node, const char* path, const std::string& values,
                           const char* type) {
      const int output = add_accessor(values, kFloat, type, num_samples, 0);
      samplers.push_back({{"input", time_accessor}, {"output", output}, {"interpolation", "LINEAR"}});
      channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", path}}}});
    };
    for (int j = 0; j < num_joints; ++j) {
      const Joint& joint = skeleton.joint(j);
      if (joint.channels.empty()) continue;
      const bool translates =
          std::any_of(joint.channels.begin(), joint.channels.end(), [](DofType c) {
            return c == DofType::kTx || c == DofType::kTy || c == DofType::kTz;
          });
      std::string rotations, translations;
      Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
      for (int k = 0; k < num_samples; ++k) {
        const Eigen::Isometry3d parent_from_joint =
            ParentFromJoint(joint, animation->frames[k].data() + skeleton.ChannelOffset(j));
        Eigen::Quaterniond q(parent_from_joint.linear());
        q.normalize();
        if (k > 0 && q.dot(previous) < 0.0) q.coeffs() = -q.coeffs();
        previous = q;
        for (double c : {q.x(), q.y(), q.z(), q.w()}) AppendPod(&rotations, static_cast<float>(c));
        const Eigen::Vector3d t = parent_from_joint.translation();
        for (int a = 0; a < 3; ++a) AppendPod(&translations, static_cast<float>(t[a]));
      }
      add_channel(j, "rotation", rotations, "VEC4");
      if (translates) add_channel(j, "translation", translations, "VEC3");
    }
    animations.push_back({{"name", animation->name}, {"samplers", samplers}, {"channels", channels}});
  }

  Json skin_joints = Json::array();
  for (int j = 0; j < num_joints; ++j) skin_joints.push_back(j);
  Json& d = *doc;
  d["asset"] = {{"version", "2.0"},
                {"generator", "Markerless body file"},
                {"extras", {{kExtrasKey, ExtrasJson(body)}}}};
  d["scene"] = 0;
  d["scenes"] = Json::array({{{"nodes", scene_nodes}}});
  d["nodes"] = nodes;
  if (!animations.empty()) d["animations"] = animations;
  d["meshes"] = Json::array({{{"name", mesh_name},
                              {"primitives", Json::array({{{"attributes", attributes},
                                                           {"indices", indices},
                                                           {"mode", kTriangles}}})}}});
  d["skins"] = Json::array({{{"name", mesh_name + "_skin"},
                             {"joints", skin_joints},
                             {"skeleton", 0},
                             {"inverseBindMatrices", inverse_binds}}});
  d["accessors"] = accessors;
  d["bufferViews"] = buffer_views;
  while (bin->size() % 4 != 0) bin->push_back('\0');
  d["buffers"] = Json::array({{{"byteLength", bin->size()}}});
}

// ---------------------------------------------------------------------------------------------
// Reading.

struct GltfFile {
  std::string path;
  Json doc;
  std::string bin;  // the GLB BIN chunk
  bool has_bin = false;
  std::vector<std::string> buffers;  // decoded data of each buffer (exactly byteLength bytes)
};

[[noreturn]] void Fail(const std::string& path, const std::string& message) {
  throw ParseError(path, 0, message);
}

std::size_t LineOfByte(std::string_view text, std::size_t byte) {
  byte = std::min(byte, text.size());
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + byte, '\n'));
}

uint32_t ReadU32(std::string_view bytes, std::size_t at) {
  uint32_t value;
  std::memcpy(&value, bytes.data() + at, sizeof(value));
  return value;
}

// An unsigned integer field of a JSON object; a ParseError naming `what` when missing or invalid.
uint64_t GetIndex(const GltfFile& file, const Json& object, const char* key,
                  const std::string& what, std::optional<uint64_t> fallback = std::nullopt) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (fallback) return *fallback;
    Fail(file.path, fmt::format("{} has no \"{}\"", what, key));
  }
  if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<int64_t>() >= 0))
    Fail(file.path,
         fmt::format("{} \"{}\" is {}, not a non-negative integer", what, key, it->dump()));
  return it->get<uint64_t>();
}

const Json& GetArrayElement(const GltfFile& file, const char* array, uint64_t index,
                            const std::string& what) {
  const auto it = file.doc.find(array);
  if (it == file.doc.end() || !it->is_array() || index >= it->size())
    Fail(file.path, fmt::format("{} refers to {} {}, which does not exist", what, array, index));
  const Json& element = (*it)[index];
  if (!element.is_object()) Fail(file.path, fmt::format("{} {} is not an object", array, index));
  return element;
}

// A validated view of an accessor's elements.
struct AccessorView {
  const char* data = nullptr;
  uint64_t count = 0;
  uint64_t stride = 0;
  int component_type = 0;
};

int ComponentSize(int type) {
  switch (type) {
    case kUnsignedByte:
      return 1;
    case kUnsignedShort:
      return 2;
    case kUnsignedInt:
    case kFloat:
      return 4;
    default:
      return 0;
  }
}

AccessorView GetAccessor(const GltfFile& file, uint64_t index, const std::string& role,
                         const char* expected_type, std::initializer_list<int> component_types) {
  const std::string what = fmt::format("accessor {} ({})", index, role);
  const Json& accessor = GetArrayElement(file, "accessors", index, role);
  if (accessor.contains("sparse")) Fail(file.path, what + " is sparse, which body files never use");
  const auto type = accessor.find("type");
  if (type == accessor.end() || !type->is_string() || type->get<std::string>() != expected_type)
    Fail(file.path, fmt::format("{} has type {}, expected {}", what,
                                type == accessor.end() ? "none" : type->dump(), expected_type));
  const int component_type = static_cast<int>(GetIndex(file, accessor, "componentType", what));
  if (std::find(component_types.begin(), component_types.end(), component_type) ==
      component_types.end())
    Fail(file.path,
         fmt::format("{} has componentType {}, which is not allowed here", what, component_type));
  const uint64_t count = GetIndex(file, accessor, "count", what);
  if (count > kMaxCount) Fail(file.path, fmt::format("{} has count {}", what, count));
  const int components = std::string_view(expected_type) == "SCALAR" ? 1
                         : std::string_view(expected_type) == "VEC3" ? 3
                         : std::string_view(expected_type) == "VEC4" ? 4
                                                                     : 16;
  const uint64_t element_size = static_cast<uint64_t>(components) * ComponentSize(component_type);
  const uint64_t view_index = GetIndex(file, accessor, "bufferView", what);
  const std::string view_what = fmt::format("buffer view {} (of {})", view_index, what);
  const Json& view = GetArrayElement(file, "bufferViews", view_index, what);
  const uint64_t buffer_index = GetIndex(file, view, "buffer", view_what);
  if (buffer_index >= file.buffers.size())
    Fail(file.path,
         fmt::format("{} refers to buffer {}, which does not exist", view_what, buffer_index));
  const std::string& buffer = file.buffers[buffer_index];
  const uint64_t view_offset = GetIndex(file, view, "byteOffset", view_what, 0);
  const uint64_t view_length = GetIndex(file, view, "byteLength", view_what);
  if (view_offset > buffer.size() || view_length > buffer.size() - view_offset)
    Fail(file.path,
         fmt::format("{} spans bytes [{}, {}) of buffer {}, which has {} bytes", view_what,
                     view_offset, view_offset + view_length, buffer_index, buffer.size()));
  const uint64_t stride = GetIndex(file, view, "byteStride", view_what, element_size);
  if (stride < element_size || stride > 252)
    Fail(file.path,
         fmt::format("{} has byteStride {} for {}-byte elements", view_what, stride, element_size));
  const uint64_t offset = GetIndex(file, accessor, "byteOffset", what, 0);
  const uint64_t end = count == 0 ? offset : offset + stride * (count - 1) + element_size;
  if (offset > view_length || end > view_length)
    Fail(file.path, fmt::format("{} reads bytes [{}, {}) of {}, which has {} bytes", what, offset,
                                end, view_what, view_length));
  AccessorView result;
  result.data = buffer.data() + view_offset + offset;
  result.count = count;
  result.stride = stride;
  result.component_type = component_type;
  return result;
}

template <typename T>
T ReadComponent(const AccessorView& view, uint64_t element, int component) {
  T value;
  std::memcpy(&value, view.data + element * view.stride + component * sizeof(T), sizeof(T));
  return value;
}

uint32_t ReadUnsigned(const AccessorView& view, uint64_t element, int component) {
  switch (view.component_type) {
    case kUnsignedByte:
      return ReadComponent<uint8_t>(view, element, component);
    case kUnsignedShort:
      return ReadComponent<uint16_t>(view, element, component);
    default:
      return ReadComponent<uint32_t>(view, element, component);
  }
}

// Parses the container (GLB or JSON text) and decodes the buffers.
GltfFile ReadGltf(const std::filesystem::path& path) {
  GltfFile file;
  file.path = path.string();
  const std::string bytes = ReadFileToString(path);
  if (bytes.empty()) Fail(file.path, "the file is empty");
  std::string_view json_text;
  if (bytes.size() >= 4 && ReadU32(bytes, 0) == kGlbMagic) {
    if (bytes.size() < 20) Fail(file.path, fmt::format("truncated GLB: {} bytes", bytes.size()));
    const uint32_t version = ReadU32(bytes, 4);
    const uint32_t length = ReadU32(bytes, 8);
    if (version != 2) Fail(file.path, fmt::format("GLB version {}, expected 2", version));
    if (length != bytes.size())
      Fail(file.path,
           fmt::format("truncated or padded GLB: the header says {} bytes, the file has {}", length,
                       bytes.size()));
    std::size_t at = 12;
    int chunk = 0;
    while (at < bytes.size()) {
      if (bytes.size() - at < 8)
        Fail(file.path, fmt::format("GLB chunk {} header at byte {} is truncated", chunk, at));
      const uint32_t chunk_length = ReadU32(bytes, at);
      const uint32_t chunk_type = ReadU32(bytes, at + 4);
      if (chunk_length > bytes.size() - at - 8)
        Fail(file.path, fmt::format("GLB chunk {} at byte {} claims {} bytes; only {} remain",
                                    chunk, at, chunk_length, bytes.size() - at - 8));
      const std::string_view data(bytes.data() + at + 8, chunk_length);
      if (chunk == 0) {
        if (chunk_type != kChunkJson) Fail(file.path, "the first GLB chunk is not JSON");
        json_text = data;
      } else if (chunk == 1 && chunk_type == kChunkBin) {
        file.bin = std::string(data);
        file.has_bin = true;
      }
      at += 8 + static_cast<std::size_t>(chunk_length);
      ++chunk;
    }
    if (chunk == 0) Fail(file.path, "the GLB has no JSON chunk");
  } else {
    if (LowerExtension(path) == ".glb")
      Fail(file.path, "not a GLB file (the first 4 bytes are not \"glTF\")");
    json_text = bytes;
  }
  try {
    file.doc = Json::parse(json_text.begin(), json_text.end());
  } catch (const Json::parse_error& e) {
    throw ParseError(file.path, LineOfByte(json_text, e.byte == 0 ? 0 : e.byte - 1),
                     fmt::format("invalid JSON: {}", e.what()));
  } catch (const Json::exception& e) {  // e.g. a number that overflows a double
    throw ParseError(file.path, 0, fmt::format("invalid JSON: {}", e.what()));
  }
  if (!file.doc.is_object()) Fail(file.path, "the glTF JSON is not an object");
  return file;
}

void DecodeBuffers(GltfFile* file) {
  const auto it = file->doc.find("buffers");
  if (it == file->doc.end()) return;
  if (!it->is_array()) Fail(file->path, "\"buffers\" is not an array");
  for (std::size_t b = 0; b < it->size(); ++b) {
    const Json& buffer = (*it)[b];
    const std::string what = fmt::format("buffer {}", b);
    if (!buffer.is_object()) Fail(file->path, what + " is not an object");
    const uint64_t length = GetIndex(*file, buffer, "byteLength", what);
    std::string data;
    const auto uri = buffer.find("uri");
    if (uri == buffer.end()) {
      if (b != 0 || !file->has_bin)
        Fail(file->path, what + " has no uri and there is no GLB BIN chunk");
      data = file->bin;
    } else {
      if (!uri->is_string()) Fail(file->path, what + " uri is not a string");
      const std::string& text = uri->get_ref<const std::string&>();
      const std::size_t comma = text.find(',');
      if (text.rfind("data:", 0) != 0 || comma == std::string::npos ||
          text.substr(0, comma).find(";base64") == std::string::npos)
        Fail(file->path,
             what + " is not an embedded base64 data URI (body files embed their data)");
      if (!DecodeBase64(std::string_view(text).substr(comma + 1), &data))
        Fail(file->path, what + " has invalid base64 data");
    }
    if (data.size() < length)
      Fail(file->path,
           fmt::format("{} holds {} bytes, its byteLength says {}", what, data.size(), length));
    data.resize(length);
    file->buffers.push_back(std::move(data));
  }
}

double LimitValue(const Json& value, double infinity) {
  return value.is_null() ? infinity : value.get<double>();
}

ChannelLimits LimitsFromJson(const Json& pair) {
  if (!pair.is_array() || pair.size() != 2)
    throw InvalidInputError(fmt::format("limits {} are not a [lower, upper] pair", pair.dump()));
  const double inf = std::numeric_limits<double>::infinity();
  return {LimitValue(pair[0], -inf), LimitValue(pair[1], inf)};
}

Eigen::VectorXd VectorFromJson(const Json& array, const std::string& what) {
  if (!array.is_array()) throw InvalidInputError(what + " is not an array");
  Eigen::VectorXd v(array.size());
  for (std::size_t i = 0; i < array.size(); ++i) v[i] = array[i].get<double>();
  return v;
}

DofType DofFromName(const std::string& name) {
  for (int t = 0; t < 6; ++t)
    if (name == DofTypeName(static_cast<DofType>(t))) return static_cast<DofType>(t);
  throw InvalidInputError(fmt::format("unknown channel '{}'", name));
}

// Rebuilds the non-mesh parts of the body from the extras.
void ReadExtras(const Json& extras, BodyModel* body) {
  const int version = extras.at("version").get<int>();
  if (extras.at("format").get<std::string>() != kExtrasKey)
    throw InvalidInputError("markerless_body extras have a wrong \"format\"");
  if (version < 1 || version > kBodyFileVersion)
    throw InvalidInputError(fmt::format("body file version {} (this build reads versions 1 to {})",
                                        version, kBodyFileVersion));
  body->name = extras.at("name").get<std::string>();
  for (const Json& j : extras.at("joints")) {
    Joint joint;
    joint.name = j.at("name").get<std::string>();
    joint.parent = j.at("parent").get<int>();
    const Eigen::VectorXd offset = VectorFromJson(j.at("offset"), "joint offset");
    const Eigen::VectorXd rest = VectorFromJson(j.at("rest_rotation"), "joint rest_rotation");
    if (offset.size() != 3 || rest.size() != 9)
      throw InvalidInputError(fmt::format("joint '{}' offset / rest_rotation have {} / {} values",
                                          joint.name, offset.size(), rest.size()));
    joint.offset_in_parent = offset;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) joint.parent_from_joint_rest(r, c) = rest[3 * r + c];
    for (const Json& channel : j.at("channels"))
      joint.channels.push_back(DofFromName(channel.get<std::string>()));
    for (const Json& limits : j.at("limits")) joint.limits.push_back(LimitsFromJson(limits));
    const std::optional<EulerOrder> order =
        EulerOrder::FromString(j.at("rotation_order").get<std::string>());
    if (!order)
      throw InvalidInputError(fmt::format("joint '{}' has rotation order {}", joint.name,
                                          j.at("rotation_order").dump()));
    joint.rotation_order = *order;
    if (j.contains("end_site")) {
      const Eigen::VectorXd end = VectorFromJson(j.at("end_site"), "joint end_site");
      if (end.size() != 3 || !end.allFinite())
        throw InvalidInputError(fmt::format("joint '{}' has a bad end site", joint.name));
      joint.end_site = Eigen::Vector3d(end);
    }
    body->skeleton.AddJoint(std::move(joint));
  }
  body->bind_frame = VectorFromJson(extras.at("bind_frame"), "bind_frame");
  const Json& layout = extras.at("layout");
  for (const Json& d : layout.at("dofs")) {
    StateDof dof;
    dof.name = d.at("name").get<std::string>();
    dof.joint = d.at("joint").get<int>();
    dof.frame_index = d.at("frame_index").get<int>();
    dof.limits = LimitsFromJson(d.at("limits"));
    body->layout.dofs.push_back(std::move(dof));
  }
  body->layout.base_frame = VectorFromJson(layout.at("base_frame"), "layout base_frame");
}

// Reads the mesh and weights of our file's primitive into body->skin.
void ReadMesh(const GltfFile& file, const Json& extras, BodyModel* body) {
  const Json& mesh = GetArrayElement(file, "meshes", 0, "the body");
  const auto primitives = mesh.find("primitives");
  if (primitives == mesh.end() || !primitives->is_array() || primitives->size() != 1 ||
      !(*primitives)[0].is_object())
    Fail(file.path, "mesh 0 must have exactly one primitive");
  const Json& primitive = (*primitives)[0];
  if (GetIndex(file, primitive, "mode", "mesh 0 primitive", kTriangles) != kTriangles)
    Fail(file.path, "mesh 0 primitive is not a triangle list (mode 4)");
  const auto attributes_it = primitive.find("attributes");
  if (attributes_it == primitive.end() || !attributes_it->is_object())
    Fail(file.path, "mesh 0 primitive has no attributes");
  const Json& attributes = *attributes_it;
  SkinMesh& skin = body->skin;
  const int num_joints = body->skeleton.NumJoints();

  const AccessorView positions =
      GetAccessor(file, GetIndex(file, attributes, "POSITION", "mesh 0 attributes"), "POSITION",
                  "VEC3", {kFloat});
  const uint64_t n = positions.count;
  skin.vertices.resize(n);
  for (uint64_t v = 0; v < n; ++v) {
    for (int k = 0; k < 3; ++k) skin.vertices[v][k] = ReadComponent<float>(positions, v, k);
    if (!skin.vertices[v].allFinite())
      Fail(file.path,
           fmt::format("POSITION of vertex {} is not finite ({}, {}, {})", v, skin.vertices[v].x(),
                       skin.vertices[v].y(), skin.vertices[v].z()));
  }
  if (attributes.contains("NORMAL")) {
    const AccessorView normals = GetAccessor(
        file, GetIndex(file, attributes, "NORMAL", "attributes"), "NORMAL", "VEC3", {kFloat});
    if (normals.count != n)
      Fail(file.path, fmt::format("NORMAL has {} elements, POSITION {}", normals.count, n));
  }
  const uint64_t index_accessor = GetIndex(file, primitive, "indices", "mesh 0 primitive");
  const AccessorView indices = GetAccessor(file, index_accessor, "indices", "SCALAR",
                                           {kUnsignedByte, kUnsignedShort, kUnsignedInt});
  if (indices.count % 3 != 0)
    Fail(file.path, fmt::format("accessor {} (indices) has {} indices, not a multiple of 3",
                                index_accessor, indices.count));
  skin.triangles.resize(indices.count / 3);
  for (uint64_t i = 0; i < indices.count; ++i) {
    const uint32_t index = ReadUnsigned(indices, i, 0);
    if (index >= n)
      Fail(file.path, fmt::format("accessor {} (indices) element {} is {}, beyond the {} vertices",
                                  index_accessor, i, index, n));
    skin.triangles[i / 3][static_cast<int>(i % 3)] = static_cast<int>(index);
  }

  std::vector<AccessorView> joint_sets, weight_sets;
  for (int s = 0;; ++s) {
    const std::string joints_name = fmt::format("JOINTS_{}", s);
    const std::string weights_name = fmt::format("WEIGHTS_{}", s);
    const bool has_joints = attributes.contains(joints_name);
    if (has_joints != attributes.contains(weights_name))
      Fail(file.path, fmt::format("{} and {} must come together", joints_name, weights_name));
    if (!has_joints) break;
    joint_sets.push_back(GetAccessor(file,
                                     GetIndex(file, attributes, joints_name.c_str(), "attributes"),
                                     joints_name, "VEC4", {kUnsignedByte, kUnsignedShort}));
    weight_sets.push_back(
        GetAccessor(file, GetIndex(file, attributes, weights_name.c_str(), "attributes"),
                    weights_name, "VEC4", {kFloat}));
    if (joint_sets.back().count != n || weight_sets.back().count != n)
      Fail(file.path,
           fmt::format("{} / {} have {} / {} elements, POSITION {}", joints_name, weights_name,
                       joint_sets.back().count, weight_sets.back().count, n));
  }
  if (joint_sets.empty()) Fail(file.path, "mesh 0 has no JOINTS_0 / WEIGHTS_0");
  std::vector<std::pair<int, float>> row;
  for (uint64_t v = 0; v < n; ++v) {
    row.clear();
    for (std::size_t s = 0; s < joint_sets.size(); ++s)
      for (int slot = 0; slot < 4; ++slot) {
        const float weight = ReadComponent<float>(weight_sets[s], v, slot);
        if (weight == 0.0f) continue;
        const uint32_t joint = ReadUnsigned(joint_sets[s], v, slot);
        if (!std::isfinite(weight) || weight < 0.0f || joint >= static_cast<uint32_t>(num_joints))
          Fail(file.path,
               fmt::format("vertex {} has weight {} for joint {} (JOINTS_{} / WEIGHTS_{}) "
                           "of a {}-joint skeleton",
                           v, weight, joint, s, s, num_joints));
        row.emplace_back(static_cast<int>(joint), weight);
      }
    skin.weights.AddVertex(row);
  }

  // The skin's joints must be the joint nodes, in joint order.
  const Json& gltf_skin = GetArrayElement(file, "skins", 0, "the body");
  const auto skin_joints = gltf_skin.find("joints");
  if (skin_joints == gltf_skin.end() || !skin_joints->is_array() ||
      skin_joints->size() != static_cast<std::size_t>(num_joints))
    Fail(file.path, fmt::format("skin 0 must list the {} joints", num_joints));
  for (int j = 0; j < num_joints; ++j) {
    const uint64_t node = (*skin_joints)[j].get<uint64_t>();
    const Json& node_json = GetArrayElement(file, "nodes", node, fmt::format("skin 0 joint {}", j));
    if (node_json.value("name", std::string()) != body->skeleton.joint(j).name)
      Fail(file.path,
           fmt::format("skin 0 joint {} is node {} named {}, expected '{}'", j, node,
                       node_json.value("name", Json()).dump(), body->skeleton.joint(j).name));
  }
  const AccessorView inverse_binds =
      GetAccessor(file, GetIndex(file, gltf_skin, "inverseBindMatrices", "skin 0"),
                  "inverseBindMatrices", "MAT4", {kFloat});
  if (inverse_binds.count != static_cast<uint64_t>(num_joints))
    Fail(file.path, fmt::format("inverseBindMatrices has {} matrices for {} joints",
                                inverse_binds.count, num_joints));
  if (extras.value("num_vertices", -1) != static_cast<int64_t>(n) ||
      extras.value("num_triangles", -1) != static_cast<int64_t>(skin.triangles.size()))
    Fail(file.path,
         fmt::format("the mesh has {} vertices and {} triangles, the extras say {} and {}", n,
                     skin.triangles.size(), extras.value("num_vertices", -1),
                     extras.value("num_triangles", -1)));
}

}  // namespace

namespace {

// The file's bytes: .gltf text with the buffer embedded as base64, or a .glb container.
std::string GltfFileBytes(const std::string& extension, const BodyModel& body, Json doc,
                          const std::string& bin) {
  std::string json_text;
  try {
    if (extension == ".gltf") {
      doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + EncodeBase64(bin);
      json_text = doc.dump(1);
    } else {
      json_text = doc.dump();
    }
  } catch (const Json::exception& e) {
    MARKERLESS_THROW(InvalidInputError, "body '{}' cannot be written as glTF JSON: {}", body.name,
                     e.what());
  }
  if (extension == ".gltf") return json_text + '\n';
  while (json_text.size() % 4 != 0) json_text.push_back(' ');
  MARKERLESS_CHECK(28 + json_text.size() + bin.size() <= std::numeric_limits<uint32_t>::max(),
                   "body '{}' is too large for a GLB file ({} bytes)", body.name,
                   28 + json_text.size() + bin.size());
  std::string bytes;
  bytes.reserve(28 + json_text.size() + bin.size());
  const auto total = static_cast<uint32_t>(12 + 8 + json_text.size() + 8 + bin.size());
  AppendPod(&bytes, kGlbMagic);
  AppendPod(&bytes, uint32_t{2});
  AppendPod(&bytes, total);
  AppendPod(&bytes, static_cast<uint32_t>(json_text.size()));
  AppendPod(&bytes, kChunkJson);
  bytes += json_text;
  AppendPod(&bytes, static_cast<uint32_t>(bin.size()));
  AppendPod(&bytes, kChunkBin);
  bytes += bin;
  return bytes;
}

void WriteGltfFile(const std::filesystem::path& path, const std::string& extension,
                   const BodyModel& body, Json doc, const std::string& bin) {
  const std::string bytes = GltfFileBytes(extension, body, std::move(doc), bin);
  WriteFileAtomically(path, [&](std::ostream& out) { out << bytes; },
                      /*binary=*/extension == ".glb");
}

// InvalidInputError naming `name` for an animation SaveAnimatedBody cannot write.
void CheckAnimation(const std::string& name, const BodyModel& body,
                    const BodyAnimation& animation) {
  MARKERLESS_REQUIRE(animation.frame_rate_hz > 0.0 && std::isfinite(animation.frame_rate_hz),
                     "{}: animation rate {} must be > 0", name, animation.frame_rate_hz);
  MARKERLESS_REQUIRE(!animation.frames.empty(), "{}: the animation has no frames", name);
  for (std::size_t k = 0; k < animation.frames.size(); ++k) {
    MARKERLESS_REQUIRE(animation.frames[k].size() == body.skeleton.NumChannels(),
                       "{}: animation frame {} has {} values, the skeleton {} channels", name, k,
                       animation.frames[k].size(), body.skeleton.NumChannels());
    MARKERLESS_REQUIRE(animation.frames[k].allFinite(),
                       "{}: animation frame {} holds a non-finite value", name, k);
  }
  MARKERLESS_REQUIRE(body.skeleton.NumChannels() > 0,
                     "{}: the skeleton has no channels to animate", name);
  const Eigen::Matrix3d& r = animation.file_from_world;
  MARKERLESS_REQUIRE(r.allFinite() && (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
                         r.determinant() > 0.0,
                     "{}: file_from_world is not a rotation", name);
}

std::string CheckedBodyExtension(const std::filesystem::path& path, const BodyModel& body) {
  const std::string extension = LowerExtension(path);
  MARKERLESS_CHECK(extension == ".glb" || extension == ".gltf",
                   "body file '{}' must end in .glb or .gltf", path.string());
  body.Validate();
  MARKERLESS_CHECK(body.bind_frame.allFinite(), "body '{}' has a non-finite bind frame", body.name);
  return extension;
}

}  // namespace

void SaveBody(const std::filesystem::path& path, const BodyModel& body) {
  const std::string extension = CheckedBodyExtension(path, body);
  Json doc;
  std::string bin;
  BuildGltf(body, nullptr, &doc, &bin);
  WriteGltfFile(path, extension, body, std::move(doc), bin);
}

void SaveAnimatedBody(const std::filesystem::path& path, const BodyModel& body,
                      const BodyAnimation& animation) {
  const std::string extension = CheckedBodyExtension(path, body);
  CheckAnimation(path.filename().string(), body, animation);
  Json doc;
  std::string bin;
  BuildGltf(body, &animation, &doc, &bin);
  WriteGltfFile(path, extension, body, std::move(doc), bin);
}

std::string AnimatedBodyGlb(const BodyModel& body, const BodyAnimation& animation) {
  body.Validate();
  MARKERLESS_CHECK(body.bind_frame.allFinite(), "body '{}' has a non-finite bind frame", body.name);
  CheckAnimation(body.name.empty() ? std::string("body") : body.name, body, animation);
  Json doc;
  std::string bin;
  BuildGltf(body, &animation, &doc, &bin);
  return GltfFileBytes(".glb", body, std::move(doc), bin);
}

// Before a glTF from another tool goes to Assimp (5.2.5 on Debian 12), which dereferences what a
// malformed file lacks (fuzzing: a .glb without "asset" crashed it in its glTF 2 importer): the
// document is a glTF 2.0 one (asset.version "2.x") and every index it holds points into its
// array (accessors -> bufferViews -> buffers; meshes' attributes, indices and materials; nodes'
// meshes, skins, cameras and children; skins' matrices, skeleton and joints; scenes' nodes;
// textures' images and samplers; the default scene), and every skin has inverseBindMatrices
// (optional in glTF, but Assimp 5.2.5 dereferences them: a second crash found by fuzzing).
// ParseError naming the first bad one.
void CheckForeignGltf(const GltfFile& file) {
  const Json& doc = file.doc;
  if (!doc.is_object()) Fail(file.path, "the glTF JSON is not an object");
  const auto asset = doc.find("asset");
  const Json* version = asset != doc.end() && asset->is_object() && asset->contains("version")
                            ? &(*asset)["version"]
                            : nullptr;
  if (version == nullptr || !version->is_string() ||
      version->get_ref<const std::string&>().rfind("2.", 0) != 0)
    Fail(file.path, "not a glTF 2.0 file: it has no asset.version \"2.x\"");
  const auto size_of = [&](const char* name) -> std::size_t {
    const auto it = doc.find(name);
    return it != doc.end() && it->is_array() ? it->size() : 0;
  };
  const auto check_index = [&](const Json& value, const char* target, const std::string& what) {
    if (!value.is_number_unsigned() || value.get<uint64_t>() >= size_of(target))
      Fail(file.path, fmt::format("{} is {}, not an index into \"{}\" ({} entries)", what,
                                  value.dump(), target, size_of(target)));
  };
  const auto check = [&](const Json& object, const char* key, const char* target,
                         const std::string& what) {
    const auto it = object.find(key);
    if (it != object.end()) check_index(*it, target, fmt::format("{} \"{}\"", what, key));
  };
  const auto check_all = [&](const Json& object, const char* key, const char* target,
                             const std::string& what) {
    const auto it = object.find(key);
    if (it == object.end()) return;
    if (!it->is_array()) Fail(file.path, fmt::format("{} \"{}\" is not an array", what, key));
    for (std::size_t i = 0; i < it->size(); ++i)
      check_index((*it)[i], target, fmt::format("{} \"{}\"[{}]", what, key, i));
  };
  const auto each = [&](const char* name, const auto& visit) {
    const auto it = doc.find(name);
    if (it == doc.end()) return;
    if (!it->is_array()) Fail(file.path, fmt::format("\"{}\" is not an array", name));
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string what = fmt::format("{}[{}]", name, i);
      if (!(*it)[i].is_object()) Fail(file.path, what + " is not an object");
      visit((*it)[i], what);
    }
  };
  each("accessors", [&](const Json& a, const std::string& what) {
    check(a, "bufferView", "bufferViews", what);
  });
  each("bufferViews",
       [&](const Json& v, const std::string& what) { check(v, "buffer", "buffers", what); });
  each("meshes", [&](const Json& mesh, const std::string& what) {
    const auto primitives = mesh.find("primitives");
    if (primitives == mesh.end() || !primitives->is_array())
      Fail(file.path, what + " has no \"primitives\" array");
    for (std::size_t p = 0; p < primitives->size(); ++p) {
      const Json& primitive = (*primitives)[p];
      const std::string where = fmt::format("{} primitive {}", what, p);
      if (!primitive.is_object()) Fail(file.path, where + " is not an object");
      const auto attributes = primitive.find("attributes");
      if (attributes == primitive.end() || !attributes->is_object())
        Fail(file.path, where + " has no \"attributes\" object");
      for (auto it = attributes->begin(); it != attributes->end(); ++it)
        check_index(it.value(), "accessors", fmt::format("{} attribute {}", where, it.key()));
      check(primitive, "indices", "accessors", where);
      check(primitive, "material", "materials", where);
    }
  });
  each("nodes", [&](const Json& node, const std::string& what) {
    check(node, "mesh", "meshes", what);
    check(node, "skin", "skins", what);
    check(node, "camera", "cameras", what);
    check_all(node, "children", "nodes", what);
  });
  each("skins", [&](const Json& skin, const std::string& what) {
    if (!skin.contains("inverseBindMatrices"))
      Fail(file.path, what + " has no \"inverseBindMatrices\" (optional in glTF, but Assimp 5.2, "
                             "which reads glTF files from other tools, crashes without them; "
                             "identity matrices will do)");
    check(skin, "inverseBindMatrices", "accessors", what);
    check(skin, "skeleton", "nodes", what);
    check_all(skin, "joints", "nodes", what);
  });
  each("scenes", [&](const Json& scene, const std::string& what) {
    check_all(scene, "nodes", "nodes", what);
  });
  each("textures", [&](const Json& texture, const std::string& what) {
    check(texture, "source", "images", what);
    check(texture, "sampler", "samplers", what);
  });
  check(doc, "scene", "scenes", "the file");
}

BodyModel LoadBody(const std::filesystem::path& path) {
  const std::string extension = LowerExtension(path);
  if (extension != ".glb" && extension != ".gltf") return ImportMesh(path);
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error))
    MARKERLESS_THROW(IoError, "{}: cannot open body file: no such file", path.string());
  GltfFile file = ReadGltf(path);
  const Json* extras = nullptr;
  {
    const auto asset = file.doc.find("asset");
    if (asset != file.doc.end() && asset->is_object()) {
      const auto asset_extras = asset->find("extras");
      if (asset_extras != asset->end() && asset_extras->is_object() &&
          asset_extras->contains(kExtrasKey))
        extras = &(*asset_extras)[kExtrasKey];
    }
  }
  if (extras == nullptr) {  // a glTF from another tool
    CheckForeignGltf(file);
    return ImportMesh(path);
  }
  BodyModel body;
  try {
    DecodeBuffers(&file);
    if (!extras->is_object()) Fail(file.path, "markerless_body extras are not an object");
    ReadExtras(*extras, &body);
    ReadMesh(file, *extras, &body);
    body.Validate();
  } catch (const ParseError&) {
    throw;
  } catch (const Json::exception& e) {
    Fail(file.path, fmt::format("bad glTF / markerless_body field: {}", e.what()));
  } catch (const InvalidInputError& e) {
    Fail(file.path, fmt::format("bad body: {}", e.what()));
  }
  return body;
}

}  // namespace markerless
