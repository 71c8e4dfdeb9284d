#include "markerless/io/calibration_io.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <ostream>
#include <regex>
#include <set>
#include <span>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include "markerless/geometry/rotation.h"
#include "markerless/io/toml_reader.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/strings.h"

namespace markerless {

namespace {

constexpr int kMaxImageSize = 1 << 20;  // pixels per side
constexpr int kMaxMatrixSide = 64;      // no calibration matrix is larger
constexpr int kMaxNesting = 64;         // nesting depth accepted in FileStorage text

// ---------------------------------------------------------------------------------------------
// Error context: "path:line: camera 'name': key 'key': message".
class Context {
 public:
  Context(std::string path, std::size_t line = 0, std::string camera = {})
      : path_(std::move(path)), line_(line), camera_(std::move(camera)) {}
  Context WithCamera(std::string camera, std::size_t line) const {
    return Context(path_, line, std::move(camera));
  }
  Context AtLine(std::size_t line) const { return Context(path_, line, camera_); }
  const std::string& path() const { return path_; }
  const std::string& camera() const { return camera_; }

  [[noreturn]] void Fail(std::string_view key, const std::string& message) const {
    std::string text;
    if (!camera_.empty()) text += fmt::format("camera '{}': ", camera_);
    if (!key.empty()) text += fmt::format("key '{}': ", key);
    throw ParseError(path_, line_, text + message);
  }

 private:
  std::string path_;
  std::size_t line_;
  std::string camera_;
};

// ---------------------------------------------------------------------------------------------
// Camera assembly shared by all readers.

int ImageDimension(double value, const Context& context, std::string_view key) {
  if (!(std::isfinite(value) && value == std::floor(value) && value >= 1 && value <= kMaxImageSize))
    context.Fail(key, fmt::format("image size {} must be a whole number of pixels >= 1", value));
  return static_cast<int>(value);
}

void CheckFinite(std::span<const double> values, const Context& context, std::string_view key) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      context.Fail(key, fmt::format("value {} is {} (must be finite)", i + 1,
                                    std::isnan(values[i]) ? "NaN" : fmt::format("{}", values[i])));
    }
  }
}

// K = [fx s cx; 0 fy cy; 0 0 1] with s = 0.
void SetIntrinsics(const Eigen::Matrix3d& k, const Context& context, std::string_view key,
                   Camera* camera) {
  CheckFinite(std::span<const double>(k.data(), 9), context, key);
  auto near = [](double a, double b) { return std::abs(a - b) <= 1e-9 * (1.0 + std::abs(b)); };
  if (!near(k(1, 0), 0) || !near(k(2, 0), 0) || !near(k(2, 1), 0) || !near(k(2, 2), 1)) {
    context.Fail(key, fmt::format("not an intrinsic matrix: last row [{} {} {}] must be [0 0 1] "
                                  "and K[1][0] = {} must be 0",
                                  k(2, 0), k(2, 1), k(2, 2), k(1, 0)));
  }
  if (std::abs(k(0, 1)) > 1e-9 * std::abs(k(0, 0)))
    context.Fail(key, fmt::format("skew K[0][1] = {} is not supported (must be 0)", k(0, 1)));
  camera->fx = k(0, 0);
  camera->fy = k(1, 1);
  camera->cx = k(0, 2);
  camera->cy = k(1, 2);
}

// OpenCV's distortion vectors: 4, 5, 8, 12 or 14 coefficients; only k1 k2 p1 p2 k3 may be nonzero.
void SetDistortion(std::span<const double> d, const Context& context, std::string_view key,
                   Camera* camera) {
  static constexpr const char* kNames[14] = {"k1", "k2", "p1", "p2", "k3", "k4",   "k5",
                                             "k6", "s1", "s2", "s3", "s4", "tauX", "tauY"};
  const std::size_t n = d.size();
  if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    context.Fail(key, fmt::format("expected 4, 5, 8, 12 or 14 distortion coefficients "
                                  "(k1 k2 p1 p2 [k3 ...]), found {}",
                                  n));
  }
  CheckFinite(d, context, key);
  for (std::size_t i = 5; i < n; ++i) {
    if (d[i] != 0.0) {
      context.Fail(key, fmt::format("distortion coefficient {} = {} is not zero: Markerless "
                                    "models k1 k2 p1 p2 k3 only (no rational, thin-prism or tilt "
                                    "terms)",
                                    kNames[i], d[i]));
    }
  }
  camera->distortion = {d[0], d[1], d[2], d[3], n >= 5 ? d[4] : 0.0};
}

// A stored rotation matrix: must be a rotation up to print rounding; returns the nearest one.
Eigen::Matrix3d RotationFromMatrix(const Eigen::Matrix3d& m, const Context& context,
                                   std::string_view key) {
  CheckFinite(std::span<const double>(m.data(), 9), context, key);
  const double orthogonality = (m.transpose() * m - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-4 || m.determinant() <= 0.0) {
    context.Fail(key, fmt::format("not a rotation matrix (|R^T R - I| = {:.3g}, det = {:.6g})",
                                  orthogonality, m.determinant()));
  }
  if (orthogonality <= 1e-14) return m;  // exact to print precision: keep the stored values
  // Nearest rotation (polar factor) R = U V^T.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& v, const Context& context,
                                   std::string_view key) {
  CheckFinite(std::span<const double>(v.data(), 3), context, key);
  return ExpRotation(v);
}

// Camera::Validate with the file context.
void FinishCamera(const Context& context, Camera* camera) {
  try {
    camera->Validate();
  } catch (const InvalidInputError& error) {
    throw ParseError(context.path(), 0, error.what());
  }
}

// Rig::Validate with the file context (duplicate names, empty rig).
void FinishRig(const std::string& path, const Rig& rig) {
  try {
    rig.Validate();
  } catch (const InvalidInputError& error) {
    throw ParseError(path, 0, error.what());
  }
}

// Rodrigues vector (axis * angle) of a rotation: what OpenCV, Pose2Sim and EasyMocap store.
Eigen::Vector3d RotationVector(const Eigen::Matrix3d& rotation) { return LogRotation(rotation); }

// ---------------------------------------------------------------------------------------------
// OpenCV FileStorage helpers.

// Bracket nesting beyond kMaxNesting is refused before the text is parsed (OpenCV's parsers, and
// recursive readers generally, overflow the stack on deeply nested input; found by fuzzing).
// Quoted scalars ("..." with backslash escapes, '...' with '' escapes, where a quote starts a
// scalar: after a delimiter or at the start of a value), # comments and, in YAML (the first
// non-blank character is not '{'), directive lines (%YAML) are skipped.
void CheckFileStorageText(std::string_view text, const std::string& path) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  const bool yaml = first != std::string_view::npos && text[first] != '{';
  int depth = 0;
  std::size_t line = 1;
  char previous = '\n';  // previous non-blank character outside quotes
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      previous = '\n';
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r') continue;
    const bool starts_value = std::string_view("\n:[{,-").find(previous) != std::string_view::npos;
    if ((c == '"' || c == '\'') && starts_value) {
      for (++i; i < text.size(); ++i) {
        if (text[i] == '\n') ++line;
        if (c == '"' && text[i] == '\\') {
          ++i;
        } else if (text[i] == c) {
          if (c == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
            ++i;
          } else {
            break;
          }
        }
      }
      previous = c;
      continue;
    }
    if ((c == '#' &&
         (previous == '\n' || (i > 0 && (text[i - 1] == ' ' || text[i - 1] == '\t')))) ||
        (yaml && c == '%' && previous == '\n')) {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '[' || c == '{') {
      if (++depth > kMaxNesting)
        throw ParseError(path, line, fmt::format("nested more than {} levels deep", kMaxNesting));
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
    previous = c;
  }
}

// ---------------------------------------------------------------------------------------------
// OpenCV FileStorage text (YAML and JSON), read with yaml-cpp.
//
// OpenCV 4.6's own FileStorage parsers loop forever on many malformed YAML inputs (fuzzing found
// six: lines dedented to no enclosing block, "----ab", "--- - m", a tag at the start of a line,
// brackets in the %YAML line, unbalanced flow brackets), and recurse once per nesting level.
// So the calibration readers take their tree from yaml-cpp 0.7 (Debian's libyaml-cpp-dev,
// fuzzed upstream, with a recursion-depth guard), which reads JSON too (YAML 1.2 is a superset
// of JSON); OpenCV FileStorage still writes the files. OpenCV's header "%YAML:1.0" (not YAML
// syntax) is blanked before parsing, its tags (!!opencv-matrix) are ignored. A plain scalar is
// an integer ([-+]digits), a real (decimal or exponent form, or .inf/.nan) or else a string; a
// quoted scalar is a string; "~", "null" and empty values are none.

// A node of the tree, with the cv::FileNode accessors the readers used.
class StorageNode {
 public:
  enum class Type { kNone, kInt, kReal, kString, kSeq, kMap };

  bool isNone() const { return type_ == Type::kNone; }
  bool isInt() const { return type_ == Type::kInt; }
  bool isReal() const { return type_ == Type::kReal; }
  bool isString() const { return type_ == Type::kString; }
  bool isSeq() const { return type_ == Type::kSeq; }
  bool isMap() const { return type_ == Type::kMap; }
  double real() const { return number_; }
  explicit operator int() const {
    return static_cast<int>(std::clamp(number_, -2147483648.0, 2147483647.0));
  }
  const std::string& string() const { return text_; }
  std::size_t size() const { return items_.size(); }
  // Map value of `key` (the first, if repeated), or a none node.
  const StorageNode& operator[](const std::string& key) const {
    if (type_ == Type::kMap)
      for (std::size_t i = 0; i < keys_.size(); ++i)
        if (keys_[i] == key) return items_[i];
    return None();
  }
  const StorageNode& operator[](int index) const {
    return index >= 0 && index < static_cast<int>(items_.size()) ? items_[index] : None();
  }
  // Sequence items, or map values in file order.
  std::vector<StorageNode>::const_iterator begin() const { return items_.begin(); }
  std::vector<StorageNode>::const_iterator end() const { return items_.end(); }

  // The tree of a FileStorage text; ParseError naming the line for text yaml-cpp cannot read.
  static StorageNode Parse(std::string text, const std::string& path);

 private:
  static const StorageNode& None() {
    static const StorageNode none;
    return none;
  }
  static StorageNode FromYaml(const YAML::Node& yaml, int depth, std::size_t* count,
                              const std::string& path);

  Type type_ = Type::kNone;
  double number_ = 0;
  std::string text_;
  std::vector<std::string> keys_;
  std::vector<StorageNode> items_;
};

StorageNode StorageNode::FromYaml(const YAML::Node& yaml, int depth, std::size_t* count,
                                  const std::string& path) {
  // Aliases share nodes, so a small text can name an exponential tree: the node count is capped.
  constexpr std::size_t kMaxNodes = 1'000'000;
  if (++*count > kMaxNodes)
    throw ParseError(path, 0, fmt::format("more than {} values (aliases?)", kMaxNodes));
  if (depth > kMaxNesting)
    throw ParseError(path, yaml.Mark().line + 1,
                     fmt::format("nested more than {} levels deep", kMaxNesting));
  StorageNode node;
  switch (yaml.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      break;
    case YAML::NodeType::Scalar: {
      const std::string& text = yaml.Scalar();
      node.text_ = text;
      node.type_ = Type::kString;
      if (yaml.Tag() == "!") break;  // quoted
      static const std::regex integer(R"([-+]?[0-9]+)");
      static const std::regex real(R"([-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?)");
      static const std::regex special(R"([-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN))");
      if (std::regex_match(text, integer)) {
        node.type_ = Type::kInt;
        node.number_ = std::strtod(text.c_str(), nullptr);
      } else if (std::regex_match(text, real)) {
        node.type_ = Type::kReal;
        node.number_ = std::strtod(text.c_str(), nullptr);
      } else if (std::regex_match(text, special)) {
        node.type_ = Type::kReal;
        node.number_ =
            text.find_first_of("nN") != std::string::npos
                ? std::numeric_limits<double>::quiet_NaN()
                : (text[0] == '-' ? -1.0 : 1.0) * std::numeric_limits<double>::infinity();
      }
      break;
    }
    case YAML::NodeType::Sequence:
      node.type_ = Type::kSeq;
      for (const YAML::Node& item : yaml)
        node.items_.push_back(FromYaml(item, depth + 1, count, path));
      break;
    case YAML::NodeType::Map:
      node.type_ = Type::kMap;
      for (const auto& entry : yaml) {
        if (!entry.first.IsScalar())
          throw ParseError(path, entry.first.Mark().line + 1, "a map key that is not text");
        node.keys_.push_back(entry.first.Scalar());
        node.items_.push_back(FromYaml(entry.second, depth + 1, count, path));
      }
      break;
  }
  return node;
}

StorageNode StorageNode::Parse(std::string text, const std::string& path) {
  CheckFileStorageText(text, path);
  // OpenCV's header line "%YAML:1.0" (or "%YAML:1.") is not a YAML directive: blanked.
  if (text.rfind("%YAML:", 0) == 0) {
    const std::size_t end = std::min(text.find('\n'), text.size());
    std::fill(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), ' ');
  }
  try {
    const YAML::Node root = YAML::Load(text);
    std::size_t count = 0;
    StorageNode node = FromYaml(root, 0, &count, path);
    if (!node.isMap())
      throw ParseError(path, 0, "not an OpenCV FileStorage file (no top-level map)");
    return node;
  } catch (const YAML::Exception& error) {
    std::string message = error.msg;
    if (message.size() > 200) message = message.substr(0, 200) + "...";
    throw ParseError(path, error.mark.is_null() ? 0 : error.mark.line + 1,
                     "malformed OpenCV FileStorage file: " + message);
  }
}

StorageNode OpenFileStorage(const std::string& text, const std::string& path) {
  return StorageNode::Parse(text, path);
}

bool IsNumber(const StorageNode& node) { return node.isInt() || node.isReal(); }

// (A key of a node that is not a map is none.)
bool Has(const StorageNode& map, std::string_view key) { return !map[std::string(key)].isNone(); }

double NodeNumber(const StorageNode& node, const Context& context, std::string_view key) {
  if (!IsNumber(node)) context.Fail(key, "expected a number");
  return node.real();
}

const StorageNode& Required(const StorageNode& map, std::string_view key, const Context& context) {
  if (!map.isMap()) context.Fail(key, "missing (the enclosing node is not a map)");
  const StorageNode& node = map[std::string(key)];
  if (node.isNone()) context.Fail(key, "missing");
  return node;
}

std::string NodeString(const StorageNode& node, const Context& context, std::string_view key) {
  if (node.isString()) return node.string();
  // EasyMocap camera names may be written as bare numbers ("names: [1, 2]").
  if (node.isInt()) return std::to_string(static_cast<int>(node));
  context.Fail(key, "expected a string");
}

struct Matrix {
  int rows = 0;
  int cols = 0;
  std::vector<double> values;  // row-major
};

// A matrix node: an opencv-matrix map (rows, cols, data), a flat sequence of numbers (a column
// vector) or a sequence of equal-length number sequences (rows), or a single number.
Matrix NodeMatrix(const StorageNode& node, const Context& context, std::string_view key) {
  Matrix matrix;
  auto number = [&](const StorageNode& element) {
    if (!IsNumber(element)) context.Fail(key, "matrix elements must be numbers");
    matrix.values.push_back(element.real());
  };
  if (node.isMap()) {
    if (!Has(node, "rows") || !Has(node, "cols") || !Has(node, "data"))
      context.Fail(key, "expected an opencv-matrix with rows, cols and data");
    const StorageNode &rows = node["rows"], &cols = node["cols"], &data = node["data"];
    if (!rows.isInt() || !cols.isInt() || !data.isSeq())
      context.Fail(key, "expected an opencv-matrix with integer rows, cols and a data sequence");
    matrix.rows = static_cast<int>(rows);
    matrix.cols = static_cast<int>(cols);
    if (matrix.rows < 1 || matrix.cols < 1 || matrix.rows > kMaxMatrixSide ||
        matrix.cols > kMaxMatrixSide) {
      context.Fail(key, fmt::format("bad matrix size {}x{}", matrix.rows, matrix.cols));
    }
    const StorageNode& dt = node["dt"];
    if (dt.isString()) {
      const std::string type = dt.string();
      if (type.size() != 1 || std::string_view("ucwsifdh").find(type[0]) == std::string_view::npos)
        context.Fail(key, fmt::format("unsupported matrix element type dt = '{}'", type));
    }
    if (static_cast<int>(data.size()) != matrix.rows * matrix.cols) {
      context.Fail(key, fmt::format("a {}x{} matrix needs {} values, data has {}", matrix.rows,
                                    matrix.cols, matrix.rows * matrix.cols, data.size()));
    }
    for (const StorageNode& element : data) number(element);
  } else if (node.isSeq()) {
    if (node.size() < 1 || node.size() > static_cast<std::size_t>(kMaxMatrixSide))
      context.Fail(key, fmt::format("bad sequence length {}", node.size()));
    matrix.rows = static_cast<int>(node.size());
    if (node[0].isSeq()) {
      matrix.cols = static_cast<int>(node[0].size());
      if (matrix.cols < 1 || matrix.cols > kMaxMatrixSide) context.Fail(key, "bad row length");
      for (const StorageNode& row : node) {
        if (!row.isSeq() || static_cast<int>(row.size()) != matrix.cols)
          context.Fail(key, fmt::format("rows must be sequences of {} numbers", matrix.cols));
        for (const StorageNode& element : row) number(element);
      }
    } else {
      matrix.cols = 1;
      for (const StorageNode& element : node) number(element);
    }
  } else if (IsNumber(node)) {
    matrix.rows = matrix.cols = 1;
    number(node);
  } else {
    context.Fail(key, "expected a matrix (opencv-matrix or sequence of numbers)");
  }
  CheckFinite(matrix.values, context, key);
  return matrix;
}

Eigen::Matrix3d Matrix3(const Matrix& m, const Context& context, std::string_view key) {
  if (m.rows != 3 || m.cols != 3)
    context.Fail(key, fmt::format("expected a 3x3 matrix, found {}x{}", m.rows, m.cols));
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m.values[3 * r + c];
  return out;
}

// A vector stored as 1xN or Nx1.
std::vector<double> VectorValues(const Matrix& m, const Context& context, std::string_view key) {
  if (m.rows != 1 && m.cols != 1)
    context.Fail(key, fmt::format("expected a vector (1xN or Nx1), found {}x{}", m.rows, m.cols));
  return m.values;
}

Eigen::Vector3d Vector3(const Matrix& m, const Context& context, std::string_view key) {
  const std::vector<double> v = VectorValues(m, context, key);
  if (v.size() != 3) context.Fail(key, fmt::format("expected 3 values, found {}", v.size()));
  return {v[0], v[1], v[2]};
}

cv::Mat ToMat(const Eigen::MatrixXd& m) {
  cv::Mat mat(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) mat.at<double>(r, c) = m(r, c);
  return mat;
}

Eigen::Matrix3d IntrinsicMatrix(const Camera& camera) {
  Eigen::Matrix3d k;
  k << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1;
  return k;
}

Eigen::MatrixXd DistortionRow(const Camera& camera) {
  Eigen::MatrixXd d(1, 5);
  for (int i = 0; i < 5; ++i) d(0, i) = camera.distortion[i];
  return d;
}

std::string ReleaseToString(cv::FileStorage* storage) {
  try {
    return storage->releaseAndGetString();
  } catch (const cv::Exception& error) {
    MARKERLESS_THROW(InvalidInputError, "cannot write calibration: {}", error.what());
  }
}

// ---------------------------------------------------------------------------------------------
// kOpenCv

Rig ReadOpenCv(const std::filesystem::path& file) {
  const std::string path = file.string();
  const Context context(path);
  const StorageNode root = OpenFileStorage(ReadFileToString(file), path);
  if (!Has(root, "cameras")) {
    if (Has(root, "names")) {
      context.Fail("cameras",
                   "missing (this looks like EasyMocap intri.yml / extri.yml: read "
                   "their folder, or name the format easymocap)");
    }
    context.Fail("cameras", "missing");
  }
  const StorageNode& cameras = root["cameras"];
  if (!cameras.isSeq() || cameras.size() == 0)
    context.Fail("cameras", "expected a non-empty sequence of cameras");
  Rig rig;
  int index = 0;
  for (const StorageNode& node : cameras) {
    const Context camera_context = context.WithCamera(fmt::format("#{}", index++), 0);
    if (!node.isMap()) camera_context.Fail("", "expected a map of camera keys");
    Camera camera;
    camera.name = NodeString(Required(node, "name", camera_context), camera_context, "name");
    const Context c = context.WithCamera(camera.name, 0);
    camera.width = ImageDimension(NodeNumber(Required(node, "image_width", c), c, "image_width"), c,
                                  "image_width");
    camera.height = ImageDimension(NodeNumber(Required(node, "image_height", c), c, "image_height"),
                                   c, "image_height");
    SetIntrinsics(Matrix3(NodeMatrix(Required(node, "K", c), c, "K"), c, "K"), c, "K", &camera);
    SetDistortion(
        VectorValues(NodeMatrix(Required(node, "distortion", c), c, "distortion"), c, "distortion"),
        c, "distortion", &camera);
    const bool has_r = Has(node, "R"), has_rvec = Has(node, "rvec");
    if (!has_r && !has_rvec) c.Fail("R", "missing (give R, a 3x3 matrix, or rvec)");
    Eigen::Matrix3d rotation;
    if (has_r)
      rotation = RotationFromMatrix(Matrix3(NodeMatrix(node["R"], c, "R"), c, "R"), c, "R");
    if (has_rvec) {
      const Eigen::Matrix3d from_vector =
          RotationFromVector(Vector3(NodeMatrix(node["rvec"], c, "rvec"), c, "rvec"), c, "rvec");
      if (has_r && RotationAngleBetween(rotation, from_vector) > 1e-6) {
        c.Fail("rvec", fmt::format("disagrees with R by {:.3g} rad",
                                   RotationAngleBetween(rotation, from_vector)));
      }
      if (!has_r) rotation = from_vector;
    }
    camera.cam_from_world.linear() = rotation;
    camera.cam_from_world.translation() =
        Vector3(NodeMatrix(Required(node, "t", c), c, "t"), c, "t");
    FinishCamera(c, &camera);
    rig.cameras.push_back(std::move(camera));
  }
  FinishRig(path, rig);
  return rig;
}

void WriteOpenCv(const std::filesystem::path& path, const Rig& rig) {
  const bool json = LowerExtension(path) == ".json";
  cv::FileStorage storage(json ? ".json" : ".yml",
                          cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                              (json ? cv::FileStorage::FORMAT_JSON : cv::FileStorage::FORMAT_YAML));
  storage << "format"
          << "markerless-calibration";
  storage << "cameras"
          << "[";
  for (const Camera& camera : rig.cameras) {
    storage << "{";
    storage << "name" << camera.name;
    storage << "image_width" << camera.width;
    storage << "image_height" << camera.height;
    storage << "K" << ToMat(IntrinsicMatrix(camera));
    storage << "distortion" << ToMat(DistortionRow(camera));
    storage << "R" << ToMat(camera.cam_from_world.linear());
    storage << "t" << ToMat(camera.cam_from_world.translation());
    storage << "}";
  }
  storage << "]";
  const std::string text = ReleaseToString(&storage);
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

// ---------------------------------------------------------------------------------------------
// kEasyMocap

bool IsFileStorageKeyText(std::string_view name) {
  if (name.empty()) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

Rig ReadEasyMocap(const std::filesystem::path& folder) {
  const std::filesystem::path intri_path = folder / "intri.yml";
  const std::filesystem::path extri_path = folder / "extri.yml";
  const std::string intri_name = intri_path.string(), extri_name = extri_path.string();
  const StorageNode intri = OpenFileStorage(ReadFileToString(intri_path), intri_name);
  const StorageNode extri = OpenFileStorage(ReadFileToString(extri_path), extri_name);
  const Context intri_context(intri_name), extri_context(extri_name);
  const StorageNode& names = Required(intri, "names", intri_context);
  if (!names.isSeq() || names.size() == 0)
    intri_context.Fail("names", "expected a non-empty sequence of camera names");
  Rig rig;
  for (const StorageNode& name_node : names) {
    Camera camera;
    camera.name = NodeString(name_node, intri_context, "names");
    const Context ci = intri_context.WithCamera(camera.name, 0);
    const Context ce = extri_context.WithCamera(camera.name, 0);
    const StorageNode &in = intri, &ex = extri;
    const std::string n = camera.name;
    SetIntrinsics(Matrix3(NodeMatrix(Required(in, "K_" + n, ci), ci, "K_" + n), ci, "K_" + n), ci,
                  "K_" + n, &camera);
    const std::string dist_key = Has(in, "dist_" + n) ? "dist_" + n : "D_" + n;
    if (Has(in, dist_key)) {
      SetDistortion(VectorValues(NodeMatrix(in[dist_key], ci, dist_key), ci, dist_key), ci,
                    dist_key, &camera);
    }
    for (const char* prefix : {"H_", "W_"}) {
      const std::string key = prefix + n;
      if (!Has(in, key)) {
        ci.Fail(key, fmt::format("missing: EasyMocap stores the image size only when it knows it; "
                                 "add 'H_{0}: <height>' and 'W_{0}: <width>' to intri.yml",
                                 n));
      }
      const int value = ImageDimension(NodeNumber(in[key], ci, key), ci, key);
      (prefix[0] == 'H' ? camera.height : camera.width) = value;
    }
    const std::string r_key = "R_" + n, rot_key = "Rot_" + n, t_key = "T_" + n;
    const bool has_r = Has(ex, r_key), has_rot = Has(ex, rot_key);
    if (!has_r && !has_rot) ce.Fail(r_key, fmt::format("missing (and no {} either)", rot_key));
    Eigen::Matrix3d rotation;
    if (has_r) {
      const Matrix r = NodeMatrix(ex[r_key], ce, r_key);
      rotation = r.rows == 3 && r.cols == 3 ? RotationFromMatrix(Matrix3(r, ce, r_key), ce, r_key)
                                            : RotationFromVector(Vector3(r, ce, r_key), ce, r_key);
    }
    if (has_rot) {
      const Eigen::Matrix3d matrix = RotationFromMatrix(
          Matrix3(NodeMatrix(ex[rot_key], ce, rot_key), ce, rot_key), ce, rot_key);
      if (has_r && RotationAngleBetween(rotation, matrix) > 1e-4) {
        ce.Fail(rot_key, fmt::format("disagrees with {} by {:.3g} rad", r_key,
                                     RotationAngleBetween(rotation, matrix)));
      }
      if (!has_r) rotation = matrix;
    }
    camera.cam_from_world.linear() = rotation;
    camera.cam_from_world.translation() =
        Vector3(NodeMatrix(Required(ex, t_key, ce), ce, t_key), ce, t_key);
    FinishCamera(ci, &camera);
    rig.cameras.push_back(std::move(camera));
  }
  FinishRig(intri_name, rig);
  return rig;
}

void WriteEasyMocap(const std::filesystem::path& folder, const Rig& rig) {
  for (const Camera& camera : rig.cameras) {
    if (!IsFileStorageKeyText(camera.name)) {
      MARKERLESS_THROW(InvalidInputError,
                       "EasyMocap calibration: camera name '{}' cannot be part of a FileStorage "
                       "key (use letters, digits, '_' and '-')",
                       camera.name);
    }
  }
  const int flags = cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML;
  cv::FileStorage intri(".yml", flags), extri(".yml", flags);
  for (cv::FileStorage* storage : {&intri, &extri}) {
    *storage << "names"
             << "[";
    for (const Camera& camera : rig.cameras) *storage << camera.name;
    *storage << "]";
  }
  for (const Camera& camera : rig.cameras) {
    const std::string& n = camera.name;
    intri << "K_" + n << ToMat(IntrinsicMatrix(camera));
    intri << "dist_" + n << ToMat(DistortionRow(camera));
    intri << "H_" + n << camera.height;
    intri << "W_" + n << camera.width;
    extri << "R_" + n << ToMat(RotationVector(camera.cam_from_world.linear()));
    extri << "Rot_" + n << ToMat(camera.cam_from_world.linear());
    extri << "T_" + n << ToMat(camera.cam_from_world.translation());
  }
  const std::string intri_text = ReleaseToString(&intri);
  const std::string extri_text = ReleaseToString(&extri);
  std::filesystem::create_directories(folder);
  WriteFileAtomically(folder / "intri.yml", [&](std::ostream& out) { out << intri_text; });
  WriteFileAtomically(folder / "extri.yml", [&](std::ostream& out) { out << extri_text; });
}

// ---------------------------------------------------------------------------------------------
// kToml (Pose2Sim / anipose)

std::vector<double> TomlNumbers(const TomlValue& value, const Context& context,
                                std::string_view key) {
  if (value.type != TomlValue::Type::kArray)
    context.Fail(key, fmt::format("expected an array of numbers, found a {}", value.TypeName()));
  std::vector<double> numbers;
  for (const TomlValue& element : value.array) {
    if (!element.IsNumber())
      context.Fail(key, fmt::format("expected numbers, found a {}", element.TypeName()));
    numbers.push_back(element.number);
  }
  CheckFinite(numbers, context, key);
  return numbers;
}

std::vector<double> TomlVector(const TomlValue& value, std::size_t size, const Context& context,
                               std::string_view key) {
  std::vector<double> numbers = TomlNumbers(value, context, key);
  if (numbers.size() != size)
    context.Fail(key, fmt::format("expected {} values, found {}", size, numbers.size()));
  return numbers;
}

const TomlValue& TomlRequired(const TomlTable& table, std::string_view key,
                              const Context& context) {
  const TomlValue* value = table.Find(key);
  if (value == nullptr) context.Fail(key, "missing");
  return *value;
}

Rig ReadToml(const std::filesystem::path& file) {
  const std::string path = file.string();
  const TomlDocument document = ParseToml(ReadFileToString(file), path);
  Rig rig;
  for (std::size_t t = 1; t < document.tables.size(); ++t) {
    const TomlTable& table = document.tables[t];
    if (table.name == "metadata") continue;
    Context c = Context(path).WithCamera(table.name, table.line);
    Camera camera;
    camera.name = table.name;
    if (const TomlValue* name = table.Find("name")) {
      if (name->type != TomlValue::Type::kString)
        c.AtLine(name->line)
            .Fail("name", fmt::format("expected a string, found a {}", name->TypeName()));
      camera.name = name->string;
      c = Context(path).WithCamera(camera.name, table.line);
    }
    auto at = [&](std::string_view key) -> std::pair<const TomlValue&, Context> {
      const TomlValue& value = TomlRequired(table, key, c);
      return {value, c.AtLine(value.line)};
    };
    if (const TomlValue* fisheye = table.Find("fisheye")) {
      if (fisheye->type != TomlValue::Type::kBool)
        c.AtLine(fisheye->line).Fail("fisheye", "expected true or false");
      if (fisheye->boolean) {
        c.AtLine(fisheye->line)
            .Fail("fisheye",
                  "fisheye cameras are not supported (Markerless "
                  "models OpenCV's pinhole distortion only)");
      }
    }
    {
      const auto [value, vc] = at("size");
      const std::vector<double> size = TomlVector(value, 2, vc, "size");
      camera.width = ImageDimension(size[0], vc, "size");
      camera.height = ImageDimension(size[1], vc, "size");
    }
    {
      const auto [value, vc] = at("matrix");
      if (value.type != TomlValue::Type::kArray || value.array.size() != 3)
        vc.Fail("matrix", "expected 3 rows [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
      Eigen::Matrix3d k;
      for (int r = 0; r < 3; ++r) {
        const std::vector<double> row = TomlVector(value.array[r], 3, vc, "matrix");
        for (int col = 0; col < 3; ++col) k(r, col) = row[col];
      }
      SetIntrinsics(k, vc, "matrix", &camera);
    }
    {
      const auto [value, vc] = at("distortions");
      SetDistortion(TomlNumbers(value, vc, "distortions"), vc, "distortions", &camera);
    }
    {
      const auto [value, vc] = at("rotation");
      const std::vector<double> r = TomlVector(value, 3, vc, "rotation");
      camera.cam_from_world.linear() =
          RotationFromVector(Eigen::Vector3d(r[0], r[1], r[2]), vc, "rotation");
    }
    {
      const auto [value, vc] = at("translation");
      const std::vector<double> v = TomlVector(value, 3, vc, "translation");
      camera.cam_from_world.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    FinishCamera(c, &camera);
    rig.cameras.push_back(std::move(camera));
  }
  if (rig.cameras.empty()) throw ParseError(path, 0, "no camera tables ([cam_01], ...)");
  FinishRig(path, rig);
  return rig;
}

std::string TomlArray(std::span<const double> values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i)
    out += (i == 0 ? " " : ", ") + TomlFloat(values[i]);
  return out + "]";
}

bool IsBareTomlKey(std::string_view key) {
  if (key.empty()) return false;
  for (char c : key) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

void WriteToml(const std::filesystem::path& path, const Rig& rig) {
  std::ostringstream out;
  for (const Camera& camera : rig.cameras) {
    if (camera.name == "metadata") {
      MARKERLESS_THROW(InvalidInputError,
                       "TOML calibration: a camera cannot be named 'metadata' (that table is "
                       "skipped by Pose2Sim)");
    }
    const Eigen::Matrix3d k = IntrinsicMatrix(camera);
    const Eigen::Vector3d r = RotationVector(camera.cam_from_world.linear());
    const Eigen::Vector3d t = camera.cam_from_world.translation();
    const std::size_t num_distortions = camera.distortion[4] == 0.0 ? 4 : 5;
    const double size[2] = {static_cast<double>(camera.width), static_cast<double>(camera.height)};
    out << "[" << (IsBareTomlKey(camera.name) ? camera.name : TomlQuote(camera.name)) << "]\n";
    out << "name = " << TomlQuote(camera.name) << "\n";
    out << "size = " << TomlArray(size) << "\n";
    out << "matrix = [";
    for (int row = 0; row < 3; ++row) {
      const double values[3] = {k(row, 0), k(row, 1), k(row, 2)};
      out << (row == 0 ? " " : ", ") << TomlArray(values);
    }
    out << "]\n";
    out << "distortions = " << TomlArray({camera.distortion.data(), num_distortions}) << "\n";
    out << "rotation = " << TomlArray({r.data(), 3}) << "\n";
    out << "translation = " << TomlArray({t.data(), 3}) << "\n";
    out << "fisheye = false\n\n";
  }
  out << "[metadata]\nadjusted = false\nerror = 0.0\n";
  const std::string text = out.str();
  WriteFileAtomically(path, [&](std::ostream& stream) { stream << text; });
}

// ---------------------------------------------------------------------------------------------
// kQualisys (.qca.txt XML), read only.

struct XmlTag {
  std::string name;  // without '/' for closing tags
  std::vector<std::pair<std::string, std::string>> attributes;
  std::size_t line = 0;
  bool closing = false;

  const std::string* Find(std::string_view key) const {
    for (const auto& [k, v] : attributes)
      if (k == key) return &v;
    return nullptr;
  }
};

// A minimal XML tag scanner: element tags with attributes; text, comments, processing
// instructions and declarations are skipped. Enough for QTM's attribute-only export.
std::vector<XmlTag> ScanXmlTags(const std::string& text, const std::string& path) {
  std::vector<XmlTag> tags;
  std::size_t line = 1;
  std::size_t i = 0;
  auto fail = [&](const std::string& message) { throw ParseError(path, line, message); };
  auto advance_to = [&](std::string_view end_marker, std::string_view what) {
    const std::size_t end = text.find(end_marker, i);
    if (end == std::string::npos) fail(fmt::format("unterminated {}", what));
    line += static_cast<std::size_t>(std::count(text.begin() + i, text.begin() + end, '\n'));
    i = end + end_marker.size();
  };
  auto is_name_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == ':' ||
           c == '.';
  };
  auto skip_space = [&]() {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) {
      if (text[i] == '\n') ++line;
      ++i;
    }
  };
  auto decode = [&](std::string_view raw) {
    std::string out;
    for (std::size_t k = 0; k < raw.size(); ++k) {
      if (raw[k] != '&') {
        out.push_back(raw[k]);
        continue;
      }
      const std::size_t semicolon = raw.find(';', k);
      if (semicolon == std::string_view::npos) fail("unterminated '&' entity in attribute value");
      const std::string_view entity = raw.substr(k + 1, semicolon - k - 1);
      if (entity == "amp")
        out.push_back('&');
      else if (entity == "lt")
        out.push_back('<');
      else if (entity == "gt")
        out.push_back('>');
      else if (entity == "quot")
        out.push_back('"');
      else if (entity == "apos")
        out.push_back('\'');
      else
        fail(fmt::format("unknown entity '&{};'", entity));
      k = semicolon;
    }
    return out;
  };
  while (i < text.size()) {
    if (text[i] != '<') {
      if (text[i] == '\n') ++line;
      ++i;
      continue;
    }
    if (text.compare(i, 4, "<!--") == 0) {
      i += 4;
      advance_to("-->", "comment");
      continue;
    }
    if (text.compare(i, 2, "<?") == 0) {
      i += 2;
      advance_to("?>", "processing instruction");
      continue;
    }
    if (text.compare(i, 2, "<!") == 0) {
      i += 2;
      advance_to(">", "declaration");
      continue;
    }
    XmlTag tag;
    tag.line = line;
    ++i;
    if (i < text.size() && text[i] == '/') {
      tag.closing = true;
      ++i;
    }
    const std::size_t name_start = i;
    while (i < text.size() && is_name_char(text[i])) ++i;
    if (i == name_start) fail("expected an element name after '<'");
    tag.name = text.substr(name_start, i - name_start);
    bool self_closing = false;
    while (true) {
      skip_space();
      if (i >= text.size()) fail(fmt::format("unterminated <{}> tag", tag.name));
      if (text[i] == '>') {
        ++i;
        break;
      }
      if (text[i] == '/' && i + 1 < text.size() && text[i + 1] == '>') {
        self_closing = true;
        i += 2;
        break;
      }
      if (tag.closing) fail(fmt::format("unexpected character in </{}> tag", tag.name));
      const std::size_t key_start = i;
      while (i < text.size() && is_name_char(text[i])) ++i;
      if (i == key_start)
        fail(fmt::format("unexpected character '{}' in <{}> tag", text[i], tag.name));
      std::string key = text.substr(key_start, i - key_start);
      skip_space();
      if (i >= text.size() || text[i] != '=')
        fail(fmt::format("attribute '{}' of <{}> has no '=' value", key, tag.name));
      ++i;
      skip_space();
      if (i >= text.size() || (text[i] != '"' && text[i] != '\''))
        fail(fmt::format("attribute '{}' of <{}> has an unquoted value", key, tag.name));
      const char quote = text[i++];
      const std::size_t end = text.find(quote, i);
      if (end == std::string::npos)
        fail(fmt::format("attribute '{}' of <{}> has an unterminated value", key, tag.name));
      const std::string raw = text.substr(i, end - i);
      line += static_cast<std::size_t>(std::count(raw.begin(), raw.end(), '\n'));
      i = end + 1;
      for (const auto& [existing, unused] : tag.attributes)
        if (existing == key)
          fail(fmt::format("attribute '{}' of <{}> appears twice", key, tag.name));
      tag.attributes.emplace_back(std::move(key), decode(raw));
    }
    tags.push_back(tag);
    if (self_closing) {
      tag.closing = true;
      tag.attributes.clear();
      tags.push_back(std::move(tag));
    }
  }
  return tags;
}

// Natural order: digit runs compare as numbers ("cam2" < "cam10").
bool NaturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i]));
    const bool db = std::isdigit(static_cast<unsigned char>(b[j]));
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::string_view na(a.data() + i, ie - i), nb(b.data() + j, je - j);
      while (na.size() > 1 && na[0] == '0') na.remove_prefix(1);
      while (nb.size() > 1 && nb[0] == '0') nb.remove_prefix(1);
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return a.size() - i < b.size() - j;
  return a < b;
}

Rig ReadQualisys(const std::filesystem::path& file) {
  const std::string path = file.string();
  const std::vector<XmlTag> tags = ScanXmlTags(ReadFileToString(file), path);
  if (tags.empty() || tags[0].name != "calibration" || tags[0].closing) {
    throw ParseError(path, tags.empty() ? 0 : tags[0].line,
                     fmt::format("not a Qualisys calibration: the root element is {}",
                                 tags.empty() ? "missing" : "<" + tags[0].name + ">"));
  }
  struct QualisysCamera {
    const XmlTag* camera = nullptr;
    const XmlTag* fov_video = nullptr;
    const XmlTag* transform = nullptr;
    const XmlTag* intrinsic = nullptr;
  };
  std::vector<QualisysCamera> found;
  QualisysCamera* open = nullptr;
  for (const XmlTag& tag : tags) {
    if (tag.name == "camera") {
      if (tag.closing) {
        open = nullptr;
      } else {
        if (open != nullptr)
          throw ParseError(path, tag.line, "<camera> inside another <camera> element");
        open = &found.emplace_back();
        open->camera = &tag;
      }
      continue;
    }
    if (open == nullptr || tag.closing) continue;
    if (tag.name == "fov_video" && !open->fov_video) open->fov_video = &tag;
    if (tag.name == "transform" && !open->transform) open->transform = &tag;
    if (tag.name == "intrinsic" && !open->intrinsic) open->intrinsic = &tag;
  }
  if (open != nullptr) throw ParseError(path, open->camera->line, "unterminated <camera> element");

  std::vector<std::pair<std::string, Camera>> cameras;
  for (const QualisysCamera& q : found) {
    const std::string* serial = q.camera->Find("serial");
    if (serial == nullptr)
      throw ParseError(path, q.camera->line, "<camera> has no serial attribute");
    const Context c = Context(path).WithCamera(*serial, q.camera->line);
    if (const std::string* model = q.camera->Find("model")) {
      const std::string lower = ToLowerAscii(*model);
      if (lower.find("video") == std::string::npos && lower.find("none") == std::string::npos)
        continue;  // a marker-only camera
    }
    if (const std::string* rotation = q.camera->Find("viewrotation")) {
      if (TrimWhitespace(*rotation) != "0") {
        c.Fail("viewrotation", fmt::format("'{}' is not supported (only 0): rotate the calibration "
                                           "to the video's orientation first",
                                           *rotation));
      }
    }
    auto element = [&](const XmlTag* tag, const char* name) -> const XmlTag& {
      if (tag == nullptr) c.Fail(fmt::format("<{}>", name), "element missing");
      return *tag;
    };
    auto number = [&](const XmlTag& tag, const char* key) {
      const std::string* text = tag.Find(key);
      const std::string what = fmt::format("<{}> {}", tag.name, key);
      if (text == nullptr) c.AtLine(tag.line).Fail(what, "attribute missing");
      const std::string value(TrimWhitespace(*text));
      char* end = nullptr;
      errno = 0;
      const double parsed = std::strtod(value.c_str(), &end);
      if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE ||
          !std::isfinite(parsed)) {
        c.AtLine(tag.line).Fail(what, fmt::format("'{}' is not a finite number", *text));
      }
      return parsed;
    };
    const XmlTag& fov = element(q.fov_video, "fov_video");
    const XmlTag& transform = element(q.transform, "transform");
    const XmlTag& intrinsic = element(q.intrinsic, "intrinsic");
    Camera camera;
    camera.name = *serial;
    const double left = number(fov, "left"), top = number(fov, "top");
    camera.width =
        ImageDimension(number(fov, "right") - left + 1, c.AtLine(fov.line), "<fov_video>");
    camera.height =
        ImageDimension(number(fov, "bottom") - top + 1, c.AtLine(fov.line), "<fov_video>");
    // QTM stores intrinsics in 1/64 pixel sub-units.
    Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
    k(0, 0) = number(intrinsic, "focalLengthU") / 64.0;
    k(1, 1) = number(intrinsic, "focalLengthV") / 64.0;
    k(0, 2) = number(intrinsic, "centerPointU") / 64.0 - left;
    k(1, 2) = number(intrinsic, "centerPointV") / 64.0 - top;
    if (const std::string* skew = intrinsic.Find("skew"); skew != nullptr) {
      k(0, 1) = number(intrinsic, "skew") / 64.0;
    }
    SetIntrinsics(k, c.AtLine(intrinsic.line), "<intrinsic>", &camera);
    const double distortion[5] = {
        number(intrinsic, "radialDistortion1"), number(intrinsic, "radialDistortion2"),
        number(intrinsic, "tangentalDistortion1"), number(intrinsic, "tangentalDistortion2"),
        number(intrinsic, "radialDistortion3")};
    SetDistortion(distortion, c.AtLine(intrinsic.line), "<intrinsic>", &camera);
    Eigen::Matrix3d m;
    static constexpr const char* kEntries[3][3] = {
        {"r11", "r12", "r13"}, {"r21", "r22", "r23"}, {"r31", "r32", "r33"}};
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) m(r, col) = number(transform, kEntries[r][col]);
    const Eigen::Vector3d centre_mm(number(transform, "x"), number(transform, "y"),
                                    number(transform, "z"));
    // OpenCV camera frame: R = diag(1, -1, -1) M, t = -R C (C in metres).
    const Eigen::Matrix3d rotation = Eigen::Vector3d(1, -1, -1).asDiagonal() *
                                     RotationFromMatrix(m, c.AtLine(transform.line), "<transform>");
    camera.cam_from_world.linear() = rotation;
    camera.cam_from_world.translation() = -rotation * (centre_mm / 1000.0);
    FinishCamera(c, &camera);
    cameras.emplace_back(*serial, std::move(camera));
  }
  if (cameras.empty()) throw ParseError(path, 0, "no video cameras in the calibration");
  std::stable_sort(cameras.begin(), cameras.end(),
                   [](const auto& a, const auto& b) { return NaturalLess(a.first, b.first); });
  Rig rig;
  for (auto& [serial, camera] : cameras) rig.cameras.push_back(std::move(camera));
  FinishRig(path, rig);
  return rig;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

CalibrationFormat DetectCalibrationFormat(const std::filesystem::path& path, bool for_writing) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) return CalibrationFormat::kEasyMocap;
  const std::string name = ToLowerAscii(path.filename().string());
  // For writing, "folder/" or a name without extension is an EasyMocap folder.
  if (for_writing && name.find('.') == std::string::npos) return CalibrationFormat::kEasyMocap;
  if (name == "intri.yml" || name == "extri.yml") return CalibrationFormat::kEasyMocap;
  if (name.ends_with(".qca.txt") || name.ends_with(".qca")) return CalibrationFormat::kQualisys;
  const std::string extension = LowerExtension(path);
  if (extension == ".toml") return CalibrationFormat::kToml;
  if (extension == ".yml" || extension == ".yaml" || extension == ".json")
    return CalibrationFormat::kOpenCv;
  MARKERLESS_THROW(InvalidInputError,
                   "'{}': cannot tell the calibration format from the name (expected .toml, "
                   ".yml, .yaml, .json, .qca.txt, or an EasyMocap folder with intri.yml and "
                   "extri.yml); name the format explicitly",
                   path.string());
}

Rig ReadCalibration(const std::filesystem::path& path, CalibrationFormat format) {
  if (format == CalibrationFormat::kAuto) format = DetectCalibrationFormat(path, false);
  switch (format) {
    case CalibrationFormat::kOpenCv:
      return ReadOpenCv(path);
    case CalibrationFormat::kToml:
      return ReadToml(path);
    case CalibrationFormat::kQualisys:
      return ReadQualisys(path);
    case CalibrationFormat::kEasyMocap: {
      std::error_code error;
      const std::filesystem::path folder =
          std::filesystem::is_directory(path, error) ? path : path.parent_path();
      return ReadEasyMocap(folder);
    }
    case CalibrationFormat::kAuto:
      break;
  }
  MARKERLESS_THROW(InvalidInputError, "bad calibration format");
}

void WriteCalibration(const std::filesystem::path& path, const Rig& rig, CalibrationFormat format) {
  rig.Validate();
  if (format == CalibrationFormat::kAuto) format = DetectCalibrationFormat(path, true);
  switch (format) {
    case CalibrationFormat::kOpenCv:
      return WriteOpenCv(path, rig);
    case CalibrationFormat::kToml:
      return WriteToml(path, rig);
    case CalibrationFormat::kEasyMocap: {
      const std::string name = ToLowerAscii(path.filename().string());
      const bool names_file = name == "intri.yml" || name == "extri.yml";
      return WriteEasyMocap(names_file ? path.parent_path() : path, rig);
    }
    case CalibrationFormat::kQualisys:
      MARKERLESS_THROW(InvalidInputError,
                       "'{}': writing Qualisys .qca.txt calibrations is not supported (write "
                       ".toml, .yml or .json)",
                       path.string());
    case CalibrationFormat::kAuto:
      break;
  }
  MARKERLESS_THROW(InvalidInputError, "bad calibration format");
}

CalibrationFormat ParseCalibrationFormat(std::string_view name) {
  const std::string lower = ToLowerAscii(name);
  if (lower == "auto") return CalibrationFormat::kAuto;
  if (lower == "opencv") return CalibrationFormat::kOpenCv;
  if (lower == "toml") return CalibrationFormat::kToml;
  if (lower == "qualisys") return CalibrationFormat::kQualisys;
  if (lower == "easymocap") return CalibrationFormat::kEasyMocap;
  MARKERLESS_THROW(InvalidInputError,
                   "unknown calibration format '{}' (expected auto, opencv, toml, qualisys or "
                   "easymocap)",
                   name);
}

std::string_view CalibrationFormatName(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kAuto:
      return "auto";
    case CalibrationFormat::kOpenCv:
      return "opencv";
    case CalibrationFormat::kToml:
      return "toml";
    case CalibrationFormat::kQualisys:
      return "qualisys";
    case CalibrationFormat::kEasyMocap:
      return "easymocap";
  }
  return "?";
}

}  // namespace markerless
