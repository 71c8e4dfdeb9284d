#include "markerless/io/asf_amc.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <ostream>
#include <queue>
#include <string_view>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>

#include "markerless/geometry/angles.h"
#include "markerless/io/text_reader.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/strings.h"

namespace markerless {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Tolerances of IsAsfCompatible [m] and for "identity rest rotation" (matrix entries).
constexpr double kOffsetTolerance = 1e-9;
constexpr double kRotationTolerance = 1e-9;

// Number of tokens of the current line before a trailing '#' comment.
std::size_t NumTokensBeforeComment(const TextReader& reader) {
  const std::vector<std::string>& tokens = reader.tokens();
  std::size_t n = 0;
  while (n < tokens.size() && tokens[n][0] != '#') ++n;
  return n;
}

// Fails unless the current line has exactly n tokens (before any comment).
void ExpectExactly(const TextReader& reader, std::size_t n, std::string_view what) {
  const std::size_t found = NumTokensBeforeComment(reader);
  if (found != n)
    reader.Fail(fmt::format("'{}' needs {} values, found {}", what, n - 1, found - 1));
}

// True for "12", "-3", "+7": an AMC frame-number line.
bool LooksLikeInteger(std::string_view text) {
  std::size_t i = (!text.empty() && (text[0] == '-' || text[0] == '+')) ? 1 : 0;
  if (i >= text.size()) return false;
  for (; i < text.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(text[i]))) return false;
  return true;
}

// ASF dof names, indexed by DofType.
constexpr const char* kDofNames[] = {"tx", "ty", "tz", "rx", "ry", "rz"};

std::optional<DofType> ParseDof(const std::string& lower) {
  for (int i = 0; i < 6; ++i)
    if (lower == kDofNames[i]) return static_cast<DofType>(i);
  return std::nullopt;
}

const char* DofName(DofType type) { return kDofNames[static_cast<int>(type)]; }

// Rotation orders in order of preference, for completing a partial dof list.
constexpr EulerOrder kPreferredOrders[] = {
    {{Axis::kZ, Axis::kY, Axis::kX}}, {{Axis::kZ, Axis::kX, Axis::kY}},
    {{Axis::kY, Axis::kZ, Axis::kX}}, {{Axis::kY, Axis::kX, Axis::kZ}},
    {{Axis::kX, Axis::kZ, Axis::kY}}, {{Axis::kX, Axis::kY, Axis::kZ}}};

// The rotation_order for a dof list (first listed rotation = applied first = rightmost factor): the
// listing reversed, completed with the missing axes. Among the orders that agree on the listed
// axes, the first of ZYX, ZXY, YZX, YXZ, XZY, XYZ is taken.
EulerOrder RotationOrderFromDofs(const std::vector<DofType>& dofs) {
  std::vector<Axis> left_to_right;
  for (auto it = dofs.rbegin(); it != dofs.rend(); ++it)
    if (IsRotation(*it)) left_to_right.push_back(DofAxis(*it));
  for (const EulerOrder& order : kPreferredOrders) {
    std::vector<Axis> restricted;
    for (Axis axis : order.axes)
      if (std::find(left_to_right.begin(), left_to_right.end(), axis) != left_to_right.end())
        restricted.push_back(axis);
    if (restricted == left_to_right) return order;
  }
  return EulerOrder::ZYX();  // unreachable: every permutation is in the list
}

// One :bonedata block (index 0 is the root), values still in file units.
struct RawBone {
  std::string name;
  std::size_t line = 0;  // line of "begin" (of ":root" for the root)
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  double length = 0.0;
  Eigen::Vector3d axis_angles = Eigen::Vector3d::Zero();  // in the order of axis_letters
  std::array<Axis, 3> axis_letters = {Axis::kX, Axis::kY, Axis::kZ};  // applied first to last
  std::vector<DofType> dofs;
  std::vector<std::pair<double, double>> limits;  // empty or one per dof
  std::size_t dof_line = 0;
  int parent = -1;                 // index into the bone list; -1 unattached
  std::size_t hierarchy_line = 0;  // where the parent was given
  std::vector<int> children;
};

// C = R_L2(a2) * R_L1(a1) * R_L0(a0) for letters L0 L1 L2 (L0 applied first).
Eigen::Matrix3d AxisFrame(const RawBone& bone, double radians_per_unit) {
  const EulerOrder order{{bone.axis_letters[2], bone.axis_letters[1], bone.axis_letters[0]}};
  const Eigen::Vector3d angles(bone.axis_angles[2], bone.axis_angles[1], bone.axis_angles[0]);
  return RotationFromEuler(angles * radians_per_unit, order);
}

class AsfParser {
 public:
  AsfParser(const std::string& text, const std::string& path) : reader_(text, path), path_(path) {}

  AsfData Parse();

 private:
  enum class Section {
    kNone,
    kHeader,
    kUnits,
    kDocumentation,
    kRoot,
    kBonedata,
    kHierarchy,
    kDone
  };

  [[noreturn]] void FailAt(std::size_t line, const std::string& message) const {
    throw ParseError(path_, line, message);
  }
  void StartSection(const std::string& keyword);
  void ParseUnitsLine();
  void ParseRootLine();
  void ParseBoneLine();
  void ParseLimits(RawBone* bone);
  void ParseHierarchyLine();
  std::vector<DofType> ParseDofList(std::size_t first_token, bool upper_case_root);
  Eigen::Vector3d Vector3(std::size_t first_token) const;
  double LimitValue(const std::string& text) const;
  int BoneIndex(const std::string& name, std::string_view where) const;
  AsfData Build();

  TextReader reader_;
  std::string path_;
  Section section_ = Section::kNone;
  std::vector<std::string> seen_sections_;
  AsfData data_;
  bool has_root_ = false;
  Eigen::Vector3d root_position_ = Eigen::Vector3d::Zero();
  std::vector<RawBone> bones_ = std::vector<RawBone>(1);  // bones_[0] is the root
  std::unordered_map<std::string, int> bone_by_name_;
  bool in_bone_ = false;
  std::vector<std::string> seen_keys_;  // keywords of the open bone block
  bool hierarchy_begun_ = false;
};

Eigen::Vector3d AsfParser::Vector3(std::size_t first_token) const {
  return {reader_.Number(first_token), reader_.Number(first_token + 1),
          reader_.Number(first_token + 2)};
}

double AsfParser::LimitValue(const std::string& text) const {
  const std::string lower = ToLowerAscii(text);
  if (lower == "inf" || lower == "+inf" || lower == "infinity" || lower == "+infinity")
    return kInfinity;
  if (lower == "-inf" || lower == "-infinity") return -kInfinity;
  return reader_.ParseNumber(text, "limits");
}

int AsfParser::BoneIndex(const std::string& name, std::string_view where) const {
  if (name == "root") return 0;
  const auto it = bone_by_name_.find(name);
  if (it == bone_by_name_.end())
    reader_.Fail(fmt::format("bone '{}' in {} is not defined in :bonedata", name, where));
  return it->second;
}

AsfData AsfParser::Parse() {
  while (reader_.NextLine()) {
    const std::string& first = reader_.token(0);
    if (first[0] == ':') {
      StartSection(first);
      continue;
    }
    switch (section_) {
      case Section::kNone:
      case Section::kHeader:
        reader_.Fail(fmt::format("unexpected '{}' outside a section", first));
      case Section::kDocumentation:
        break;  // free text
      case Section::kUnits:
        ParseUnitsLine();
        break;
      case Section::kRoot:
        ParseRootLine();
        break;
      case Section::kBonedata:
        ParseBoneLine();
        break;
      case Section::kHierarchy:
        ParseHierarchyLine();
        break;
      case Section::kDone:
        reader_.Fail(fmt::format("unexpected '{}' after the end of :hierarchy", first));
    }
  }
  if (in_bone_) reader_.Fail("the last bone block has no 'end' (file truncated?)");
  if (section_ == Section::kHierarchy && hierarchy_begun_)
    reader_.Fail(":hierarchy has no 'end' (file truncated?)");
  if (!has_root_) reader_.Fail("missing :root section");
  return Build();
}

void AsfParser::StartSection(const std::string& keyword) {
  if (in_bone_) reader_.Fail(fmt::format("'{}' inside a bone block (missing 'end')", keyword));
  if (section_ == Section::kHierarchy && hierarchy_begun_)
    reader_.Fail(fmt::format("'{}' inside :hierarchy (missing 'end')", keyword));
  const std::string lower = ToLowerAscii(keyword);
  if (std::find(seen_sections_.begin(), seen_sections_.end(), lower) != seen_sections_.end())
    reader_.Fail(fmt::format("section '{}' given twice", keyword));
  seen_sections_.push_back(lower);
  const std::size_t num_tokens = NumTokensBeforeComment(reader_);
  if (lower == ":version") {
    section_ = Section::kHeader;
  } else if (lower == ":name") {
    section_ = Section::kHeader;
    std::string name;
    for (std::size_t i = 1; i < num_tokens; ++i) name += (i > 1 ? " " : "") + reader_.token(i);
    data_.name = name;
  } else if (lower == ":documentation") {
    section_ = Section::kDocumentation;
  } else {
    if (num_tokens != 1)
      reader_.Fail(fmt::format("unexpected '{}' after '{}'", reader_.token(1), keyword));
    if (lower == ":units") {
      section_ = Section::kUnits;
    } else if (lower == ":root") {
      section_ = Section::kRoot;
      has_root_ = true;
      bones_[0].name = "root";
      bones_[0].line = reader_.line_number();
    } else if (lower == ":bonedata") {
      section_ = Section::kBonedata;
    } else if (lower == ":hierarchy") {
      section_ = Section::kHierarchy;
    } else {
      reader_.Fail(fmt::format("unknown keyword '{}'", keyword));
    }
  }
}

void AsfParser::ParseUnitsLine() {
  const std::string key = ToLowerAscii(reader_.token(0));
  ExpectExactly(reader_, 2, key);
  if (key == "mass") {
    reader_.Number(1);
  } else if (key == "length") {
    const double scale = reader_.Number(1);
    if (!(scale > 0.0) || !std::isfinite(0.0254 / scale))
      reader_.Fail(fmt::format("length unit '{}' must be a positive number", reader_.token(1)));
    data_.units.length_scale = scale;
  } else if (key == "angle") {
    const std::string unit = ToLowerAscii(reader_.token(1));
    if (unit == "deg" || unit == "degree" || unit == "degrees") {
      data_.units.degrees = true;
    } else if (unit == "rad" || unit == "radian" || unit == "radians") {
      data_.units.degrees = false;
    } else {
      reader_.Fail(fmt::format("unknown angle unit '{}' (expected deg or rad)", reader_.token(1)));
    }
  } else {
    reader_.Fail(fmt::format("unknown keyword '{}' in :units", reader_.token(0)));
  }
}

std::vector<DofType> AsfParser::ParseDofList(std::size_t first_token, bool root) {
  std::vector<DofType> dofs;
  const std::size_t num_tokens = NumTokensBeforeComment(reader_);
  for (std::size_t i = first_token; i < num_tokens; ++i) {
    const std::string lower = ToLowerAscii(reader_.token(i));
    if (lower == "l") reader_.Fail("dof 'l' (bone length) is not supported");
    const std::optional<DofType> type = ParseDof(lower);
    if (!type)
      reader_.Fail(
          fmt::format("unknown {} '{}'", root ? "root order channel" : "dof", reader_.token(i)));
    if (std::find(dofs.begin(), dofs.end(), *type) != dofs.end())
      reader_.Fail(fmt::format("dof '{}' listed twice", reader_.token(i)));
    dofs.push_back(*type);
  }
  return dofs;
}

void AsfParser::ParseRootLine() {
  RawBone& root = bones_[0];
  const std::string key = ToLowerAscii(reader_.token(0));
  if (std::find(seen_keys_.begin(), seen_keys_.end(), ":root " + key) != seen_keys_.end())
    reader_.Fail(fmt::format("'{}' given twice in :root", reader_.token(0)));
  seen_keys_.push_back(":root " + key);
  if (key == "order") {
    root.dofs = ParseDofList(1, true);
    root.dof_line = reader_.line_number();
  } else if (key == "axis") {
    ExpectExactly(reader_, 2, "axis");
    const std::optional<EulerOrder> letters = EulerOrder::FromString(reader_.token(1));
    if (!letters) reader_.Fail(fmt::format("bad axis order '{}'", reader_.token(1)));
    root.axis_letters = letters->axes;
  } else if (key == "position") {
    ExpectExactly(reader_, 4, "position");
    root_position_ = Vector3(1);
  } else if (key == "orientation") {
    ExpectExactly(reader_, 4, "orientation");
    root.axis_angles = Vector3(1);
  } else {
    reader_.Fail(fmt::format("unknown keyword '{}' in :root", reader_.token(0)));
  }
}

void AsfParser::ParseBoneLine() {
  const std::string key = ToLowerAscii(reader_.token(0));
  if (!in_bone_) {
    if (key != "begin")
      reader_.Fail(fmt::format("expected 'begin' in :bonedata, found '{}'", reader_.token(0)));
    ExpectExactly(reader_, 1, "begin");
    in_bone_ = true;
    seen_keys_.clear();
    bones_.emplace_back();
    bones_.back().line = reader_.line_number();
    return;
  }
  RawBone& bone = bones_.back();
  if (key == "end") {
    ExpectExactly(reader_, 1, "end");
    for (const char* required : {"name", "direction", "length"})
      if (std::find(seen_keys_.begin(), seen_keys_.end(), required) == seen_keys_.end())
        reader_.Fail(fmt::format("bone block (from line {}) has no '{}'", bone.line, required));
    if (!bone.dofs.empty() && bone.limits.empty())
      bone.limits.assign(bone.dofs.size(), {-kInfinity, kInfinity});
    in_bone_ = false;
    return;
  }
  if (std::find(seen_keys_.begin(), seen_keys_.end(), key) != seen_keys_.end())
    reader_.Fail(fmt::format("'{}' given twice in one bone", reader_.token(0)));
  seen_keys_.push_back(key);
  if (key == "begin") {
    reader_.Fail("'begin' inside a bone block (missing 'end')");
  } else if (key == "id" || key == "bodymass" || key == "cofmass") {
    ExpectExactly(reader_, 2, key);
    reader_.Number(1);
  } else if (key == "name") {
    ExpectExactly(reader_, 2, "name");
    const std::string& name = reader_.token(1);
    if (ToLowerAscii(name) == "root" || ToLowerAscii(name) == "begin" ||
        ToLowerAscii(name) == "end")
      reader_.Fail(fmt::format("bone name '{}' is reserved", name));
    if (!bone_by_name_.emplace(name, static_cast<int>(bones_.size()) - 1).second)
      reader_.Fail(fmt::format("bone name '{}' defined twice", name));
    bone.name = name;
  } else if (key == "direction") {
    ExpectExactly(reader_, 4, "direction");
    bone.direction = Vector3(1);
  } else if (key == "length") {
    ExpectExactly(reader_, 2, "length");
    bone.length = reader_.Number(1);
    if (bone.length < 0.0) reader_.Fail(fmt::format("negative length '{}'", reader_.token(1)));
  } else if (key == "axis") {
    const std::size_t n = NumTokensBeforeComment(reader_);
    if (n != 4 && n != 5) ExpectExactly(reader_, 5, "axis");
    bone.axis_angles = Vector3(1);
    if (n == 5) {
      const std::optional<EulerOrder> letters = EulerOrder::FromString(reader_.token(4));
      if (!letters) reader_.Fail(fmt::format("bad axis order '{}'", reader_.token(4)));
      bone.axis_letters = letters->axes;
    }
  } else if (key == "dof") {
    bone.dofs = ParseDofList(1, false);
    bone.dof_line = reader_.line_number();
  } else if (key == "limits") {
    ParseLimits(&bone);
  } else {
    reader_.Fail(fmt::format("unknown keyword '{}' in a bone block", reader_.token(0)));
  }
}

// "limits (lo hi)" followed by further "(lo hi)" lines; one pair per dof.
void AsfParser::ParseLimits(RawBone* bone) {
  if (bone->dof_line == 0) reader_.Fail("'limits' before 'dof'");
  const std::size_t limits_line = reader_.line_number();
  std::vector<std::pair<double, double>> limits;
  std::size_t first_token = 1;
  while (true) {
    std::string text;
    const std::size_t n = NumTokensBeforeComment(reader_);
    for (std::size_t i = first_token; i < n; ++i) text += reader_.token(i) + " ";
    // Pairs "(lo hi)" with any spacing.
    std::size_t pos = 0;
    auto skip_space = [&] {
      while (pos < text.size() && text[pos] == ' ') ++pos;
    };
    auto read_value = [&]() -> std::string {
      skip_space();
      const std::size_t start = pos;
      while (pos < text.size() && text[pos] != ' ' && text[pos] != ')' && text[pos] != '(') ++pos;
      if (pos == start) reader_.Fail(fmt::format("limits: expected a number in '{}'", text));
      return text.substr(start, pos - start);
    };
    while (true) {
      skip_space();
      if (pos >= text.size()) break;
      if (text[pos] != '(')
        reader_.Fail(fmt::format("limits: expected '(' at '{}'", text.substr(pos)));
      ++pos;
      const double lower = LimitValue(read_value());
      const double upper = LimitValue(read_value());
      skip_space();
      if (pos >= text.size() || text[pos] != ')')
        reader_.Fail(fmt::format("limits: expected ')' in '{}'", text));
      ++pos;
      if (lower > upper)
        reader_.Fail(fmt::format("limits: lower bound {} above upper bound {}", lower, upper));
      limits.emplace_back(lower, upper);
    }
    // Continuation lines start with '('.
    if (!reader_.NextLine()) break;
    if (reader_.token(0)[0] != '(') {
      reader_.UnreadLine();
      break;
    }
    first_token = 0;
  }
  if (limits.size() != bone->dofs.size())
    FailAt(limits_line, fmt::format("{} limits for {} dofs", limits.size(), bone->dofs.size()));
  bone->limits = std::move(limits);
}

void AsfParser::ParseHierarchyLine() {
  const std::string key = ToLowerAscii(reader_.token(0));
  const std::size_t n = NumTokensBeforeComment(reader_);
  if (key == "begin" && !hierarchy_begun_) {
    ExpectExactly(reader_, 1, "begin");
    hierarchy_begun_ = true;
    return;
  }
  if (key == "end" && hierarchy_begun_) {
    ExpectExactly(reader_, 1, "end");
    section_ = Section::kDone;
    return;
  }
  const int parent = BoneIndex(reader_.token(0), ":hierarchy");
  if (n < 2)
    reader_.Fail(fmt::format(":hierarchy line for '{}' names no children", reader_.token(0)));
  for (std::size_t i = 1; i < n; ++i) {
    const std::string& name = reader_.token(i);
    if (name == "root") reader_.Fail("'root' cannot be a child in :hierarchy");
    const int child = BoneIndex(name, ":hierarchy");
    RawBone& bone = bones_[child];
    if (bone.parent >= 0)
      reader_.Fail(fmt::format("bone '{}' has two parents, '{}' and '{}'", name,
                               bones_[bone.parent].name, reader_.token(0)));
    if (child == parent) reader_.Fail(fmt::format("bone '{}' is its own parent", name));
    bone.parent = parent;
    bone.hierarchy_line = reader_.line_number();
    bones_[parent].children.push_back(child);
  }
}

AsfData AsfParser::Build() {
  const int num_bones = static_cast<int>(bones_.size());
  // Topological order, parents first, smallest :bonedata index first among the ready bones
  // (so a file already in parent-first order keeps its order).
  std::vector<int> order;
  std::priority_queue<int, std::vector<int>, std::greater<int>> ready;
  ready.push(0);
  while (!ready.empty()) {
    const int bone = ready.top();
    ready.pop();
    order.push_back(bone);
    for (int child : bones_[bone].children) ready.push(child);
  }
  if (static_cast<int>(order.size()) != num_bones) {
    std::vector<char> placed(num_bones, 0);
    for (int bone : order) placed[bone] = 1;
    for (int b = 1; b < num_bones; ++b) {
      if (placed[b]) continue;
      // Walk up: either to a bone with no parent (unattached), or num_bones steps, which
      // ends inside the cycle that keeps b from the root.
      int top = b;
      for (int steps = 0; steps < num_bones && bones_[top].parent >= 0; ++steps)
        top = bones_[top].parent;
      if (bones_[top].parent < 0)
        FailAt(bones_[top].line, fmt::format("bone '{}' is not attached to the root in :hierarchy",
                                             bones_[top].name));
      FailAt(bones_[top].hierarchy_line,
             fmt::format("bone '{}' is part of a cycle in :hierarchy", bones_[top].name));
    }
  }

  const double metres_per_unit = data_.units.MetresPerUnit();
  const double radians_per_unit = data_.units.degrees ? kDegree : 1.0;
  std::vector<Eigen::Matrix3d> world_from_bone(num_bones);
  std::vector<Eigen::Vector3d> bone_vector(num_bones);  // world, metres
  for (int b = 0; b < num_bones; ++b) {
    world_from_bone[b] = AxisFrame(bones_[b], radians_per_unit);
    // "direction" is meant to be a unit vector (CMU's are to ~1e-7); normalised so that the
    // bone is exactly "length" long.
    const double norm = bones_[b].direction.norm();
    const Eigen::Vector3d direction =
        norm > 0.0 ? Eigen::Vector3d(bones_[b].direction / norm) : Eigen::Vector3d::Zero();
    bone_vector[b] = direction * (bones_[b].length * metres_per_unit);
    if (!world_from_bone[b].allFinite() || !bone_vector[b].allFinite())
      FailAt(bones_[b].line, fmt::format("bone '{}' has out-of-range values", bones_[b].name));
  }

  std::vector<int> joint_of_bone(num_bones, -1);
  for (int b : order) {
    const RawBone& bone = bones_[b];
    Joint joint;
    joint.name = bone.name;
    if (b == 0) {
      joint.offset_in_parent = root_position_ * metres_per_unit;
      joint.parent_from_joint_rest = world_from_bone[0];
    } else {
      const int p = bone.parent;
      joint.parent = joint_of_bone[p];
      const Eigen::Matrix3d parent_from_world = world_from_bone[p].transpose();
      joint.offset_in_parent =
          p == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(parent_from_world * bone_vector[p]);
      joint.parent_from_joint_rest = parent_from_world * world_from_bone[b];
      if (bone.children.empty() && !bone_vector[b].isZero(0.0))
        joint.end_site = Eigen::Vector3d(world_from_bone[b].transpose() * bone_vector[b]);
    }
    joint.channels = bone.dofs;
    joint.rotation_order = RotationOrderFromDofs(bone.dofs);
    bool has_translation = false;
    for (std::size_t c = 0; c < bone.dofs.size(); ++c) {
      const double factor = IsRotation(bone.dofs[c]) ? radians_per_unit : metres_per_unit;
      has_translation = has_translation || !IsRotation(bone.dofs[c]);
      double lower = bone.limits.empty() ? -kInfinity : bone.limits[c].first * factor;
      double upper = bone.limits.empty() ? kInfinity : bone.limits[c].second * factor;
      if (std::isnan(lower) || std::isnan(upper))
        FailAt(bone.line, fmt::format("bone '{}' has out-of-range limits", bone.name));
      joint.limits.push_back({lower, upper});
    }
    if (b != 0 && has_translation && !joint.parent_from_joint_rest.isIdentity(kRotationTolerance))
      FailAt(bone.dof_line,
             fmt::format("bone '{}' has translation dofs but an axis different from its "
                         "parent's; this is not supported",
                         bone.name));
    if (!joint.offset_in_parent.allFinite() || (joint.end_site && !joint.end_site->allFinite()))
      FailAt(bone.line, fmt::format("bone '{}' has out-of-range values", bone.name));
    joint_of_bone[b] = data_.skeleton.AddJoint(std::move(joint));
  }
  return std::move(data_);
}

// ---------------------------------------------------------------------------------------------
// Writing.

bool IsReservedName(const std::string& name) {
  const std::string lower = ToLowerAscii(name);
  return lower == "begin" || lower == "end";
}

bool IsTokenName(const std::string& name) {
  if (name.empty() || name[0] == '#' || name[0] == ':' || name[0] == '(') return false;
  for (char c : name)
    if (std::isspace(static_cast<unsigned char>(c)) || c == '#' ||
        static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return false;
  return !LooksLikeInteger(name);
}

// A joint's bone vector in its own frame [m]: its children's common offset, else its end site.
Eigen::Vector3d BoneVector(const Skeleton& skeleton, int j) {
  const std::vector<int> children = skeleton.Children(j);
  if (!children.empty()) return skeleton.joint(children[0]).offset_in_parent;
  return skeleton.joint(j).end_site.value_or(Eigen::Vector3d::Zero());
}

std::string Num(double value) { return fmt::format("{}", value == 0.0 ? 0.0 : value); }

void CheckCompatible(const Skeleton& skeleton) {
  std::string why;
  if (!IsAsfCompatible(skeleton, &why))
    MARKERLESS_THROW(InvalidInputError, "the skeleton cannot be written as ASF: {}", why);
}

std::string LimitText(double value) {
  if (value == kInfinity) return "inf";
  if (value == -kInfinity) return "-inf";
  return Num(value);
}

void CheckStream(std::ostream& out, const char* what) {
  if (!out) MARKERLESS_THROW(IoError, "writing the {} stream failed", what);
}

}  // namespace

std::vector<int> AsfDofOrder(const Joint& joint) {
  std::vector<int> order;
  for (int c = 0; c < static_cast<int>(joint.channels.size()); ++c)
    if (!IsRotation(joint.channels[c])) order.push_back(c);
  for (int k = 2; k >= 0; --k)
    for (int c = 0; c < static_cast<int>(joint.channels.size()); ++c)
      if (IsRotation(joint.channels[c]) &&
          DofAxis(joint.channels[c]) == joint.rotation_order.axes[k])
        order.push_back(c);
  return order;
}

bool IsAsfCompatible(const Skeleton& skeleton, std::string* why) {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (skeleton.NumJoints() == 0) return fail("the skeleton has no joints");
  if (skeleton.joint(0).end_site) return fail("the root joint has an end site");
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const Joint& joint = skeleton.joint(j);
    if (j > 0) {
      if (!IsTokenName(joint.name) || IsReservedName(joint.name) || joint.name == "root")
        return fail(
            fmt::format("joint {} has the name '{}', which ASF cannot hold", j, joint.name));
      bool has_translation = false;
      for (DofType type : joint.channels) has_translation |= !IsRotation(type);
      if (has_translation && !joint.parent_from_joint_rest.isIdentity(kRotationTolerance))
        return fail(
            fmt::format("joint '{}' has translation channels and a rest rotation", joint.name));
    }
    for (std::size_t c = 0; c < joint.limits.size(); ++c)
      if (!(joint.limits[c].lower <= joint.limits[c].upper))
        return fail(fmt::format("joint '{}' channel {} has limits [{}, {}], which ASF cannot hold",
                                joint.name, DofTypeName(joint.channels[c]), joint.limits[c].lower,
                                joint.limits[c].upper));
    const std::vector<int> children = skeleton.Children(j);
    for (int child : children) {
      const Eigen::Vector3d& offset = skeleton.joint(child).offset_in_parent;
      if (j == 0 && offset.norm() > kOffsetTolerance)
        return fail(fmt::format("joint '{}' (a child of the root) has a non-zero offset",
                                skeleton.joint(child).name));
      if ((offset - skeleton.joint(children[0]).offset_in_parent).norm() > kOffsetTolerance)
        return fail(fmt::format("joint '{}' has children at different offsets ('{}' and '{}')",
                                joint.name, skeleton.joint(children[0]).name,
                                skeleton.joint(child).name));
    }
    if (j > 0 && !children.empty() && joint.end_site)
      return fail(fmt::format("joint '{}' has both children and an end site", joint.name));
  }
  return true;
}

AsfData ParseAsf(const std::string& text, const std::string& path_for_messages) {
  AsfParser parser(text, path_for_messages);
  return parser.Parse();
}

AsfData ReadAsf(const std::filesystem::path& path) {
  return ParseAsf(ReadFileToString(path), path.string());
}

Motion ParseAmc(const std::string& text, const std::string& path_for_messages, const AsfData& asf) {
  const Skeleton& skeleton = asf.skeleton;
  const int num_channels = skeleton.NumChannels();
  const int num_joints = skeleton.NumJoints();
  TextReader reader(text, path_for_messages);
  bool degrees = asf.units.degrees;
  std::vector<double> factor;  // file value -> metres / radians, per channel of a frame
  std::vector<double> values;  // all frames, row-major
  std::vector<char> seen(num_joints, 0);
  int num_frames = 0;
  long long frame_number = 0;
  std::size_t frame_line = 0;

  auto check_frame_complete = [&] {
    for (int j = 0; j < num_joints; ++j)
      if (!seen[j] && !skeleton.joint(j).channels.empty())
        throw ParseError(path_for_messages, frame_line,
                         fmt::format("frame {} has no line for bone '{}' (file truncated?)",
                                     frame_number, skeleton.joint(j).name));
  };

  while (reader.NextLine()) {
    const std::size_t num_tokens = NumTokensBeforeComment(reader);
    const std::string& first = reader.token(0);
    if (first[0] == ':') {
      if (num_frames > 0) reader.Fail(fmt::format("'{}' after the first frame", first));
      if (num_tokens != 1)
        reader.Fail(fmt::format("unexpected '{}' after '{}'", reader.token(1), first));
      const std::string lower = ToLowerAscii(first);
      if (lower == ":degrees") {
        degrees = true;
      } else if (lower == ":radians") {
        degrees = false;
      } else if (lower != ":fully-specified") {
        reader.Fail(fmt::format("unknown keyword '{}'", first));
      }
      continue;
    }
    if (num_tokens == 1 && LooksLikeInteger(first)) {
      const int number = reader.Integer(0);
      if (num_frames > 0) {
        check_frame_complete();
        if (number != frame_number + 1)
          reader.Fail(fmt::format("frame number {} out of sequence (expected {})", number,
                                  frame_number + 1));
      } else {
        const double radians_per_unit = degrees ? kDegree : 1.0;
        factor.resize(num_channels);
        for (int j = 0; j < num_joints; ++j) {
          const Joint& joint = skeleton.joint(j);
          for (std::size_t c = 0; c < joint.channels.size(); ++c)
            factor[skeleton.ChannelOffset(j) + c] =
                IsRotation(joint.channels[c]) ? radians_per_unit : asf.units.MetresPerUnit();
        }
      }
      frame_number = number;
      frame_line = reader.line_number();
      ++num_frames;
      values.resize(values.size() + num_channels, 0.0);
      std::fill(seen.begin(), seen.end(), 0);
      continue;
    }
    if (num_frames == 0)
      reader.Fail(fmt::format("bone line '{}' before the first frame number", first));
    const std::optional<int> joint_index = skeleton.FindJoint(first);
    if (!joint_index) reader.Fail(fmt::format("bone '{}' is not in the ASF skeleton", first));
    const int j = *joint_index;
    if (seen[j]) reader.Fail(fmt::format("bone '{}' given twice in frame {}", first, frame_number));
    seen[j] = 1;
    const Joint& joint = skeleton.joint(j);
    if (num_tokens - 1 != joint.channels.size())
      reader.Fail(fmt::format("bone '{}' has {} dofs in the ASF, but this line has {} values",
                              first, joint.channels.size(), num_tokens - 1));
    double* row = values.data() + values.size() - num_channels;
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const int channel = skeleton.ChannelOffset(j) + static_cast<int>(c);
      const double value = reader.Number(c + 1) * factor[channel];
      if (!std::isfinite(value))
        reader.Fail(
            fmt::format("value '{}' of bone '{}' is out of range", reader.token(c + 1), first));
      row[channel] = value;
    }
  }
  if (num_frames > 0) check_frame_complete();

  Motion motion;
  motion.frames.resize(num_frames, num_channels);
  if (!values.empty())
    motion.frames = Eigen::Map<const FrameMatrix>(values.data(), num_frames, num_channels);
  return motion;
}

Motion ReadAmc(const std::filesystem::path& path, const AsfData& asf) {
  return ParseAmc(ReadFileToString(path), path.string(), asf);
}

void WriteAsf(std::ostream& out, const Skeleton& skeleton, const AsfUnits& units) {
  CheckCompatible(skeleton);
  MARKERLESS_CHECK(units.length_scale > 0.0 && std::isfinite(units.MetresPerUnit()),
                   "bad ASF length scale {}", units.length_scale);
  const double units_per_metre = 1.0 / units.MetresPerUnit();
  const double units_per_radian = units.degrees ? 1.0 / kDegree : 1.0;
  const int num_joints = skeleton.NumJoints();
  std::vector<Eigen::Matrix3d> world_from_joint(num_joints);
  for (int j = 0; j < num_joints; ++j) {
    const Joint& joint = skeleton.joint(j);
    world_from_joint[j] =
        j == 0 ? joint.parent_from_joint_rest
               : Eigen::Matrix3d(world_from_joint[joint.parent] * joint.parent_from_joint_rest);
  }
  // "ax ay az" with C = Rz(az) Ry(ay) Rx(ax) (axis letters XYZ).
  auto axis_angles = [&](const Eigen::Matrix3d& world_from_bone) {
    const Eigen::Vector3d zyx = EulerFromRotation(world_from_bone, EulerOrder::ZYX());
    return fmt::format("{} {} {}", Num(zyx[2] * units_per_radian), Num(zyx[1] * units_per_radian),
                       Num(zyx[0] * units_per_radian));
  };
  auto limits_text = [&](const Joint& joint, int c) {
    const double factor = IsRotation(joint.channels[c]) ? units_per_radian : units_per_metre;
    return fmt::format("({} {})", LimitText(joint.limits[c].lower * factor),
                       LimitText(joint.limits[c].upper * factor));
  };

  out << "# ASF written by Markerless\n:version 1.10\n:name markerless\n:units\n  mass 1.0\n";
  out << "  length " << Num(units.length_scale) << "\n  angle " << (units.degrees ? "deg" : "rad")
      << "\n:documentation\n  Joint origins are bone starts; see markerless/io/asf_amc.h.\n";
  const Joint& root = skeleton.joint(0);
  out << ":root\n  order";
  for (int c : AsfDofOrder(root)) {
    std::string name = DofName(root.channels[c]);
    for (char& ch : name) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    out << " " << name;
  }
  const Eigen::Vector3d position = root.offset_in_parent * units_per_metre;
  out << "\n  axis XYZ\n  position " << Num(position.x()) << " " << Num(position.y()) << " "
      << Num(position.z()) << "\n  orientation " << axis_angles(world_from_joint[0]) << "\n";
  out << ":bonedata\n";
  for (int j = 1; j < num_joints; ++j) {
    const Joint& joint = skeleton.joint(j);
    const Eigen::Vector3d vector_in_world = world_from_joint[j] * BoneVector(skeleton, j);
    const double length = vector_in_world.norm();
    const Eigen::Vector3d direction =
        length > 0.0 ? Eigen::Vector3d(vector_in_world / length) : Eigen::Vector3d::UnitZ();
    out << "  begin\n    id " << j << "\n    name " << joint.name << "\n    direction "
        << Num(direction.x()) << " " << Num(direction.y()) << " " << Num(direction.z())
        << "\n    length " << Num(length * units_per_metre) << "\n    axis "
        << axis_angles(world_from_joint[j]) << " XYZ\n";
    const std::vector<int> dof_order = AsfDofOrder(joint);
    if (!dof_order.empty()) {
      out << "    dof";
      for (int c : dof_order) out << " " << DofName(joint.channels[c]);
      out << "\n    limits";
      for (std::size_t k = 0; k < dof_order.size(); ++k)
        out << (k == 0 ? " " : "\n           ") << limits_text(joint, dof_order[k]);
      out << "\n";
    }
    out << "  end\n";
  }
  out << ":hierarchy\n  begin\n";
  for (int j = 0; j < num_joints; ++j) {
    const std::vector<int> children = skeleton.Children(j);
    if (children.empty()) continue;
    out << "    " << (j == 0 ? std::string("root") : skeleton.joint(j).name);
    for (int child : children) out << " " << skeleton.joint(child).name;
    out << "\n";
  }
  out << "  end\n";
  CheckStream(out, "ASF");
}

void WriteAsf(const std::filesystem::path& path, const Skeleton& skeleton, const AsfUnits& units) {
  CheckCompatible(skeleton);
  WriteFileAtomically(path, [&](std::ostream& out) { WriteAsf(out, skeleton, units); });
}

void WriteAmc(std::ostream& out, const Skeleton& skeleton, const Motion& motion,
              const AsfUnits& units) {
  CheckCompatible(skeleton);
  MARKERLESS_CHECK(units.length_scale > 0.0 && std::isfinite(units.MetresPerUnit()),
                   "bad ASF length scale {}", units.length_scale);
  MARKERLESS_CHECK(motion.frames.cols() == skeleton.NumChannels(),
                   "the motion has {} values per frame, the skeleton {} channels",
                   motion.frames.cols(), skeleton.NumChannels());
  const double units_per_metre = 1.0 / units.MetresPerUnit();
  const double units_per_radian = units.degrees ? 1.0 / kDegree : 1.0;
  std::vector<std::vector<int>> dof_orders;
  for (const Joint& joint : skeleton.joints()) dof_orders.push_back(AsfDofOrder(joint));
  out << "# AMC written by Markerless\n:FULLY-SPECIFIED\n"
      << (units.degrees ? ":DEGREES\n" : ":RADIANS\n");
  std::string line;
  for (int f = 0; f < motion.NumFrames(); ++f) {
    out << (f + 1) << "\n";
    for (int j = 0; j < skeleton.NumJoints(); ++j) {
      const Joint& joint = skeleton.joint(j);
      if (joint.channels.empty()) continue;
      line = j == 0 ? std::string("root") : joint.name;
      for (int c : dof_orders[j]) {
        const double value = motion.frames(f, skeleton.ChannelOffset(j) + c);
        MARKERLESS_CHECK(std::isfinite(value), "frame {} joint '{}' channel {} is {}", f,
                         joint.name, DofTypeName(joint.channels[c]), value);
        line += ' ';
        line += Num(value * (IsRotation(joint.channels[c]) ? units_per_radian : units_per_metre));
      }
      line += '\n';
      out << line;
    }
  }
  CheckStream(out, "AMC");
}

void WriteAmc(const std::filesystem::path& path, const Skeleton& skeleton, const Motion& motion,
              const AsfUnits& units) {
  CheckCompatible(skeleton);
  WriteFileAtomically(path, [&](std::ostream& out) { WriteAmc(out, skeleton, motion, units); });
}

}  // namespace markerless
