#include "markerless/io/bvh.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <ostream>
#include <unordered_set>
#include <utility>
#include <vector>

#include "markerless/body/skeleton_convert.h"
#include "markerless/geometry/angles.h"
#include "markerless/io/text_reader.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {
namespace {

constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;
constexpr double kMetresPerCmuUnit = 0.0254 / 0.45;  // ASF "length 0.45": 1 unit = 1/0.45 inch

// Walks the tokens of a TextReader across lines (BVH has no comments).
class TokenCursor {
 public:
  explicit TokenCursor(TextReader* reader) : reader_(reader) {}

  // The next token, or nullptr at the end of the file.
  const std::string* Next() {
    while (index_ >= reader_->NumTokens()) {
      if (!reader_->NextLine("")) return nullptr;
      index_ = 0;
    }
    return &reader_->tokens()[index_++];
  }
  // A copy of the next token (the next line replaces the reader's tokens); ParseError naming
  // `what` at the end of the file.
  std::string Require(std::string_view what) {
    const std::string* token = Next();
    if (token == nullptr) reader_->Fail(fmt::format("unexpected end of file, expected {}", what));
    return *token;
  }
  // The tokens left on the current line (consumed).
  std::vector<std::string> RestOfLine() {
    std::vector<std::string> rest;
    while (index_ < reader_->NumTokens()) rest.push_back(reader_->tokens()[index_++]);
    return rest;
  }
  bool AtLineEnd() const { return index_ >= reader_->NumTokens(); }
  const TextReader& reader() const { return *reader_; }
  [[noreturn]] void Fail(const std::string& message) const { reader_->Fail(message); }

 private:
  TextReader* reader_;
  std::size_t index_ = 0;
};

// A finite number; fast path for plain numbers, TextReader's checks (and message) otherwise.
double ParseValue(const TextReader& reader, const std::string& token, std::string_view what) {
  double value = 0.0;
  const char* end = token.data() + token.size();
  const auto [ptr, error] = std::from_chars(token.data(), end, value);
  if (error == std::errc() && ptr == end && std::isfinite(value)) return value;
  return reader.ParseNumber(token, what);  // throws unless e.g. "+1.5"
}

std::optional<DofType> ChannelFromName(const std::string& name) {
  if (name.size() != 9) return std::nullopt;  // "Xposition", "Zrotation"
  std::string lower;
  for (char c : name) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const int axis = lower[0] - 'x';
  if (axis < 0 || axis > 2) return std::nullopt;
  const std::string_view kind(lower.data() + 1, 8);
  if (kind == "position") return static_cast<DofType>(axis);
  if (kind == "rotation") return static_cast<DofType>(3 + axis);
  return std::nullopt;
}

const char* ChannelName(DofType type) {
  static const char* kNames[] = {"Xposition", "Yposition", "Zposition",
                                 "Xrotation", "Yrotation", "Zrotation"};
  return kNames[static_cast<int>(type)];
}

// Rotation order from the order in which rotation channels are listed, completed with the
// missing axes (whose angle is always 0, so where they go does not matter).
EulerOrder OrderFromChannels(const std::vector<DofType>& channels) {
  EulerOrder order;
  bool used[3] = {false, false, false};
  int n = 0;
  for (DofType type : channels) {
    if (!IsRotation(type)) continue;
    order.axes[n++] = DofAxis(type);
    used[static_cast<int>(DofAxis(type))] = true;
  }
  for (int a = 0; a < 3; ++a)
    if (!used[a]) order.axes[n++] = static_cast<Axis>(a);
  return order;
}

struct Block {
  int joint = -1;         // joint whose block this is (or that owns the End Site)
  bool end_site = false;  // an End Site block
  bool has_offset = false;
  bool has_channels = false;
};

// Parses HIERARCHY up to and including the MOTION keyword. Joints come out in file order
// (depth first, so parents before children); offsets and end sites in file units.
std::vector<Joint> ParseHierarchy(TokenCursor& cursor) {
  const std::string* first = cursor.Next();
  if (first == nullptr) cursor.Fail("empty file, expected 'HIERARCHY'");
  if (*first != "HIERARCHY") cursor.Fail(fmt::format("expected 'HIERARCHY', found '{}'", *first));

  std::vector<Joint> joints;
  std::unordered_set<std::string> names;
  std::vector<Block> stack;  // open '{' blocks, innermost last
  auto expect_open_brace = [&cursor](bool brace_on_line, const std::string& what) {
    if (brace_on_line) return;
    const std::string token = cursor.Require(fmt::format("'{{' after {}", what));
    if (token != "{") cursor.Fail(fmt::format("expected '{{' after {}, found '{}'", what, token));
  };
  // Splits a trailing "{" off the rest of a ROOT/JOINT/End line.
  auto take_line = [&cursor](std::vector<std::string>* rest) {
    *rest = cursor.RestOfLine();
    if (!rest->empty() && rest->back() == "{") {
      rest->pop_back();
      return true;
    }
    return false;
  };

  while (true) {
    const std::string* token_pointer = cursor.Next();
    if (token_pointer == nullptr) {
      if (!stack.empty())
        cursor.Fail(fmt::format("unexpected end of file: {} '{{' not closed (unbalanced braces)",
                                stack.size()));
      if (joints.empty()) cursor.Fail("unexpected end of file, expected 'ROOT'");
      cursor.Fail("missing MOTION section");
    }
    const std::string token = *token_pointer;  // a copy: reading on replaces the line's tokens
    if (token == "ROOT" || token == "JOINT") {
      const bool is_root = token == "ROOT";
      if (is_root && !joints.empty())
        cursor.Fail(stack.empty() ? "a second ROOT is not supported (one skeleton per file)"
                                  : "ROOT inside a joint block");
      if (!is_root && stack.empty())
        cursor.Fail(joints.empty() ? "JOINT before ROOT" : "JOINT outside the ROOT block");
      if (!is_root && stack.back().end_site) cursor.Fail("JOINT inside an End Site block");
      std::vector<std::string> rest;
      const bool brace_on_line = take_line(&rest);
      if (rest.empty()) cursor.Fail(fmt::format("{} without a name", token));
      std::string name = rest[0];
      for (std::size_t i = 1; i < rest.size(); ++i) name += " " + rest[i];
      if (!names.insert(name).second) cursor.Fail(fmt::format("duplicate joint name '{}'", name));
      Joint joint;
      joint.name = name;
      joint.parent = is_root ? -1 : stack.back().joint;
      joints.push_back(std::move(joint));
      expect_open_brace(brace_on_line, fmt::format("{} '{}'", token, name));
      stack.push_back({static_cast<int>(joints.size()) - 1, false, false, false});
    } else if (token == "End") {
      std::vector<std::string> rest;
      const bool brace_on_line = take_line(&rest);
      if (rest.size() != 1 || rest[0] != "Site")
        cursor.Fail(fmt::format("expected 'End Site', found 'End{}{}'", rest.empty() ? "" : " ",
                                rest.empty() ? "" : rest[0]));
      if (stack.empty() || stack.back().end_site)
        cursor.Fail("End Site outside a joint block");
      const int owner = stack.back().joint;
      if (joints[owner].end_site)
        cursor.Fail(fmt::format("joint '{}' has a second End Site, which is not supported",
                                joints[owner].name));
      expect_open_brace(brace_on_line, "End Site");
      joints[owner].end_site = Eigen::Vector3d::Zero();
      stack.push_back({owner, true, false, false});
    } else if (token == "OFFSET") {
      if (stack.empty()) cursor.Fail("OFFSET outside a joint block");
      Block& block = stack.back();
      Joint& joint = joints[block.joint];
      const std::string owner =
          block.end_site ? fmt::format("End Site of '{}'", joint.name) : "'" + joint.name + "'";
      if (block.has_offset) cursor.Fail(fmt::format("second OFFSET in {}", owner));
      block.has_offset = true;
      Eigen::Vector3d offset;
      for (int k = 0; k < 3; ++k) {
        const std::string what = fmt::format("OFFSET {} of {}", "xyz"[k], owner);
        offset[k] = ParseValue(cursor.reader(), cursor.Require(what), what);
      }
      if (block.end_site) joint.end_site = offset;
      else joint.offset_in_parent = offset;
    } else if (token == "CHANNELS") {
      if (stack.empty() || stack.back().end_site) cursor.Fail("CHANNELS outside a joint block");
      Block& block = stack.back();
      Joint& joint = joints[block.joint];
      if (block.has_channels) cursor.Fail(fmt::format("second CHANNELS in '{}'", joint.name));
      block.has_channels = true;
      const std::string count_token = cursor.Require("the number of CHANNELS");
      int count = -1;
      const auto [ptr, error] =
          std::from_chars(count_token.data(), count_token.data() + count_token.size(), count);
      if (error != std::errc() || ptr != count_token.data() + count_token.size() || count < 0 ||
          count > 6)
        cursor.Fail(fmt::format("CHANNELS count '{}' of '{}' is not an integer from 0 to 6",
                                count_token, joint.name));
      bool seen[6] = {false, false, false, false, false, false};
      for (int c = 0; c < count; ++c) {
        const std::string name = cursor.Require(fmt::format("{} channel names", count));
        const std::optional<DofType> type = ChannelFromName(name);
        if (!type)
          cursor.Fail(fmt::format(
              "bad channel name '{}' of '{}' (expected Xposition .. Zposition, Xrotation .. "
              "Zrotation)",
              name, joint.name));
        if (seen[static_cast<int>(*type)])
          cursor.Fail(fmt::format("channel '{}' of '{}' listed twice", name, joint.name));
        seen[static_cast<int>(*type)] = true;
        joint.channels.push_back(*type);
      }
      joint.rotation_order = OrderFromChannels(joint.channels);
    } else if (token == "}") {
      if (stack.empty()) cursor.Fail("unbalanced '}'");
      const Block block = stack.back();
      stack.pop_back();
      if (!block.has_offset)
        cursor.Fail(block.end_site
                        ? fmt::format("End Site of '{}' has no OFFSET", joints[block.joint].name)
                        : fmt::format("joint '{}' has no OFFSET", joints[block.joint].name));
    } else if (token == "MOTION") {
      if (!stack.empty())
        cursor.Fail(fmt::format("MOTION inside the hierarchy: {} '{{' not closed (unbalanced "
                                "braces)",
                                stack.size()));
      if (joints.empty()) cursor.Fail("MOTION before any ROOT");
      return joints;
    } else if (token == "{") {
      cursor.Fail("unexpected '{' (unbalanced braces)");
    } else if (token == "HIERARCHY") {
      cursor.Fail("second 'HIERARCHY'");
    } else {
      cursor.Fail(fmt::format("unknown keyword '{}'", token));
    }
  }
}

// Largest side of the bounding box of the rest-pose joint origins and end sites (file units).
double RestExtent(const std::vector<Joint>& joints) {
  std::vector<Eigen::Vector3d> position(joints.size());
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const Joint& joint = joints[j];
    position[j] = joint.offset_in_parent;
    if (joint.parent >= 0) position[j] += position[joint.parent];
    low = low.cwiseMin(position[j]);
    high = high.cwiseMax(position[j]);
    if (joint.end_site) {
      low = low.cwiseMin(position[j] + *joint.end_site);
      high = high.cwiseMax(position[j] + *joint.end_site);
    }
  }
  return (high - low).maxCoeff();
}

// Whether a joint name reads back unchanged: printable words separated by single spaces, and
// no braces (a trailing "{" would open the block).
bool IsBvhName(const std::string& name) {
  if (name.empty() || name.front() == ' ' || name.back() == ' ') return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (c < 0x20 || c == 0x7f || c == '{' || c == '}') return false;
    if (c == ' ' && name[i + 1] == ' ') return false;
  }
  return true;
}

void AppendNumber(fmt::memory_buffer* buffer, double value) {
  // 10 significant digits; tiny values as 0 (no "-0" or "1e-17" from round-off).
  if (std::abs(value) < 1e-11) value = 0.0;
  fmt::format_to(std::back_inserter(*buffer), "{:.10g}", value);
}

}  // namespace

std::optional<double> DetectBvhUnit(double extent) {
  if (!std::isfinite(extent)) return std::nullopt;
  if (extent >= 1.0 && extent <= 2.5) return 1.0;
  if (extent >= 17.0 && extent <= 45.0) return kMetresPerCmuUnit;
  if (extent > 45.0 && extent <= 100.0) return 0.0254;
  if (extent >= 100.0 && extent <= 250.0) return 0.01;
  if (extent >= 1000.0 && extent <= 2500.0) return 0.001;
  return std::nullopt;
}

BvhData ParseBvh(const std::string& text, const std::string& path_for_messages,
                 const BvhReadOptions& options) {
  MARKERLESS_CHECK(std::isfinite(options.metres_per_unit) && options.metres_per_unit >= 0.0,
                   "BVH metres per unit must be >= 0 (0: detect), got {}",
                   options.metres_per_unit);
  std::string body = text;
  if (body.size() >= 3 && body.compare(0, 3, "\xEF\xBB\xBF") == 0) body.erase(0, 3);  // UTF-8 BOM
  const std::size_t text_size = body.size();
  TextReader reader(std::move(body), path_for_messages);
  TokenCursor cursor(&reader);
  std::vector<Joint> joints = ParseHierarchy(cursor);

  int num_channels = 0;
  for (const Joint& joint : joints) num_channels += static_cast<int>(joint.channels.size());

  // MOTION header.
  const std::string frames_key = cursor.Require("'Frames:'");
  if (frames_key != "Frames:") cursor.Fail(fmt::format("expected 'Frames:', found '{}'", frames_key));
  const std::string count_token = cursor.Require("the number of frames");
  std::int64_t num_frames = -1;
  {
    const auto [ptr, error] =
        std::from_chars(count_token.data(), count_token.data() + count_token.size(), num_frames);
    if (error != std::errc() || ptr != count_token.data() + count_token.size() || num_frames < 0 ||
        num_frames > std::numeric_limits<int>::max())
      cursor.Fail(fmt::format("Frames: '{}' is not a non-negative integer", count_token));
  }
  const std::string frame_key = cursor.Require("'Frame Time:'");
  const std::string time_key = frame_key == "Frame" ? cursor.Require("'Frame Time:'") : frame_key;
  if (frame_key != "Frame" || time_key != "Time:")
    cursor.Fail(fmt::format("expected 'Frame Time:', found '{}'",
                            frame_key == "Frame" ? "Frame " + time_key : frame_key));
  const std::string time_token = cursor.Require("the frame time");
  const double frame_time = ParseValue(reader, time_token, "Frame Time");
  if (frame_time <= 0.0) cursor.Fail(fmt::format("Frame Time '{}' is not positive", time_token));
  if (!cursor.AtLineEnd())
    cursor.Fail(fmt::format("unexpected '{}' after the frame time", cursor.RestOfLine()[0]));

  // Channel names for messages ("Hips Xrotation").
  std::vector<std::string> channel_names;
  std::vector<bool> is_rotation;
  for (const Joint& joint : joints)
    for (DofType type : joint.channels) {
      channel_names.push_back(joint.name + " " + ChannelName(type));
      is_rotation.push_back(IsRotation(type));
    }

  // Frame lines: exactly num_channels values each. Storage grows with the lines actually read,
  // so a wrong "Frames:" cannot make us allocate more than the file holds.
  std::vector<double> values;
  if (num_channels > 0)
    values.reserve(static_cast<std::size_t>(std::min<std::int64_t>(
                       num_frames, static_cast<std::int64_t>(text_size / (2 * num_channels) + 1))) *
                   num_channels);
  for (std::int64_t f = 0; f < num_frames && num_channels > 0; ++f) {
    if (!reader.NextLine(""))
      reader.Fail(fmt::format("unexpected end of file: 'Frames:' says {} frames, found {} motion "
                              "lines",
                              num_frames, f));
    if (reader.NumTokens() != static_cast<std::size_t>(num_channels))
      reader.Fail(fmt::format("motion line {}: expected {} values (one per channel), found {}",
                              f + 1, num_channels, reader.NumTokens()));
    for (int c = 0; c < num_channels; ++c) {
      const std::string& token = reader.tokens()[c];
      double value = 0.0;
      const char* end = token.data() + token.size();
      const auto [ptr, error] = std::from_chars(token.data(), end, value);
      if (error != std::errc() || ptr != end || !std::isfinite(value))
        value = reader.ParseNumber(
            token, fmt::format("motion line {}, value {} ({})", f + 1, c + 1, channel_names[c]));
      values.push_back(value);
    }
  }
  if (reader.NextLine(""))
    reader.Fail(fmt::format("unexpected '{}' after the {} frames that 'Frames:' announces",
                            reader.tokens()[0], num_frames));

  // Units.
  double metres_per_unit = options.metres_per_unit;
  if (metres_per_unit == 0.0) {
    const double extent = RestExtent(joints);
    const std::optional<double> detected = DetectBvhUnit(extent);
    if (!detected)
      MARKERLESS_THROW(InvalidInputError,
                       "{}: cannot tell the length unit of this BVH file: its rest pose is {} "
                       "units across, which fits none of m [1, 2.5], CMU units [17, 45], inches "
                       "[45, 100], cm [100, 250], mm [1000, 2500]; give the scale explicitly "
                       "(metres per unit, e.g. --bvh-scale)",
                       path_for_messages, extent);
    metres_per_unit = *detected;
  }

  BvhData data;
  data.metres_per_unit = metres_per_unit;
  for (Joint& joint : joints) {
    joint.offset_in_parent *= metres_per_unit;
    if (joint.end_site) *joint.end_site *= metres_per_unit;
    try {
      data.skeleton.AddJoint(std::move(joint));
    } catch (const InvalidInputError& error) {
      throw ParseError(path_for_messages, 0, error.what());
    }
  }
  data.motion.frame_time = frame_time;
  const int stored_frames = num_channels > 0 ? static_cast<int>(values.size() / num_channels)
                                             : static_cast<int>(num_frames);
  data.motion.frames.resize(stored_frames, num_channels);
  for (int f = 0; f < stored_frames; ++f)
    for (int c = 0; c < num_channels; ++c) {
      const double value = values[static_cast<std::size_t>(f) * num_channels + c];
      data.motion.frames(f, c) = value * (is_rotation[c] ? kDegree : metres_per_unit);
    }
  return data;
}

BvhData ReadBvh(const std::filesystem::path& path, const BvhReadOptions& options) {
  return ParseBvh(ReadFileToString(path), path.string(), options);
}

bool BvhWriteOptions::Check() const {
  return std::isfinite(metres_per_unit) && metres_per_unit > 0.0;
}

void WriteBvh(std::ostream& out, const Skeleton& skeleton, const Motion& motion,
              const BvhWriteOptions& options) {
  MARKERLESS_CHECK(options.Check(), "BVH metres per unit must be finite and > 0, got {}",
                   options.metres_per_unit);
  MARKERLESS_CHECK(skeleton.NumJoints() > 0, "cannot write a BVH file of an empty skeleton");
  MARKERLESS_CHECK(motion.frames.cols() == skeleton.NumChannels(),
                   "the motion has {} values per frame, the skeleton {} channels",
                   motion.frames.cols(), skeleton.NumChannels());
  MARKERLESS_CHECK(std::isfinite(motion.frame_time) && motion.frame_time > 0,
                   "the frame time must be finite and > 0, got {}", motion.frame_time);
  MARKERLESS_CHECK(motion.frames.allFinite(), "the motion holds NaN or infinite values");
  for (const Joint& joint : skeleton.joints())
    MARKERLESS_CHECK(IsBvhName(joint.name),
                     "joint name '{}' cannot be written to BVH (control characters, braces or "
                     "repeated spaces)",
                     joint.name);

  // Identity rest, every rotation in options.rotation_order.
  const SkeletonMotion converted = ToIdentityRest(skeleton, motion, options.rotation_order);
  const Skeleton& s = converted.skeleton;
  const double units_per_metre = 1.0 / options.metres_per_unit;
  const int num_joints = s.NumJoints();

  // Which channels each joint gets in the file.
  std::vector<bool> writes_position(num_joints), writes_rotation(num_joints);
  for (int j = 0; j < num_joints; ++j) {
    const Joint& joint = s.joint(j);
    const bool has_translation = std::any_of(joint.channels.begin(), joint.channels.end(),
                                             [](DofType t) { return !IsRotation(t); });
    writes_position[j] = joint.parent < 0 || has_translation;
    writes_rotation[j] = joint.parent < 0 || !joint.channels.empty();
  }

  // HIERARCHY, depth first without recursion; `written` is the joint order of a motion line.
  fmt::memory_buffer buffer;
  auto out_it = std::back_inserter(buffer);
  std::vector<std::vector<int>> children(num_joints);
  for (int j = 1; j < num_joints; ++j) children[s.joint(j).parent].push_back(j);
  std::vector<int> written;
  std::vector<std::pair<int, std::size_t>> stack = {{0, 0}};  // joint, next child
  fmt::format_to(out_it, "HIERARCHY\n");
  auto indent = [&](std::size_t depth) { buffer.append(std::string(depth, '\t')); };
  auto offset_line = [&](std::size_t depth, const Eigen::Vector3d& offset) {
    indent(depth);
    buffer.append(std::string_view("OFFSET"));
    for (int k = 0; k < 3; ++k) {
      buffer.push_back(' ');
      AppendNumber(&buffer, offset[k] * units_per_metre);
    }
    buffer.push_back('\n');
  };
  while (!stack.empty()) {
    auto& [j, next_child] = stack.back();
    const std::size_t depth = stack.size() - 1;
    const Joint& joint = s.joint(j);
    if (next_child == 0) {
      indent(depth);
      fmt::format_to(out_it, "{} {}\n", joint.parent < 0 ? "ROOT" : "JOINT", joint.name);
      indent(depth);
      buffer.append(std::string_view("{\n"));
      // The root's position goes into its channels, so that readers that take root positions
      // as absolute agree.
      offset_line(depth + 1,
                  joint.parent < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(joint.offset_in_parent));
      const int count = (writes_position[j] ? 3 : 0) + (writes_rotation[j] ? 3 : 0);
      indent(depth + 1);
      fmt::format_to(out_it, "CHANNELS {}", count);
      if (writes_position[j]) buffer.append(std::string_view(" Xposition Yposition Zposition"));
      if (writes_rotation[j])
        for (Axis axis : options.rotation_order.axes)
          fmt::format_to(out_it, " {}rotation", static_cast<char>('X' + static_cast<int>(axis)));
      buffer.push_back('\n');
      written.push_back(j);
    }
    if (next_child < children[j].size()) {
      const int child = children[j][next_child++];
      stack.emplace_back(child, 0);
      continue;
    }
    if (joint.end_site) {
      indent(depth + 1);
      buffer.append(std::string_view("End Site\n"));
      indent(depth + 1);
      buffer.append(std::string_view("{\n"));
      offset_line(depth + 2, *joint.end_site);
      indent(depth + 1);
      buffer.append(std::string_view("}\n"));
    }
    indent(depth);
    buffer.append(std::string_view("}\n"));
    stack.pop_back();
  }
  fmt::format_to(out_it, "MOTION\nFrames: {}\nFrame Time: {}\n", motion.NumFrames(),
                 motion.frame_time);
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));

  // Frame lines.
  for (int f = 0; f < converted.motion.NumFrames(); ++f) {
    buffer.clear();
    const double* frame = converted.motion.frames.row(f).data();
    bool first_value = true;
    auto value = [&](double v) {
      if (!first_value) buffer.push_back(' ');
      first_value = false;
      AppendNumber(&buffer, v);
    };
    for (int j : written) {
      const Joint& joint = s.joint(j);
      const double* q = frame + s.ChannelOffset(j);
      Eigen::Vector3d translation = Eigen::Vector3d::Zero();
      double angle_about[3] = {0.0, 0.0, 0.0};
      for (std::size_t c = 0; c < joint.channels.size(); ++c) {
        const int axis = static_cast<int>(DofAxis(joint.channels[c]));
        if (IsRotation(joint.channels[c])) angle_about[axis] = q[c];
        else translation[axis] = q[c];
      }
      if (joint.parent < 0) translation += joint.offset_in_parent;
      if (writes_position[j])
        for (int k = 0; k < 3; ++k) value(translation[k] * units_per_metre);
      if (writes_rotation[j])
        for (Axis axis : options.rotation_order.axes)
          value(angle_about[static_cast<int>(axis)] * kDegreesPerRadian);
    }
    buffer.push_back('\n');
    out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  }
  if (!out) MARKERLESS_THROW(IoError, "write error while writing a BVH file");
}

void WriteBvh(const std::filesystem::path& path, const Skeleton& skeleton, const Motion& motion,
              const BvhWriteOptions& options) {
  WriteFileAtomically(path, [&](std::ostream& out) { WriteBvh(out, skeleton, motion, options); });
}

}  // namespace markerless
