// Hand-written rather than through a library: Debian 12 packages no C3D library (ezc3d and btk are
// not in its archive), and the subset written here is small and fixed by the specification.
#include "markerless/io/c3d.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <ostream>
#include <vector>

#include <fmt/format.h>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

namespace {

static_assert(std::endian::native == std::endian::little, "the C3D writer assumes a little-endian host");

constexpr int kBlockBytes = 512;
constexpr uint8_t kKey = 0x50;
constexpr int kIntel = 84, kDec = 85, kMips = 86;
constexpr int kEventLabelKey = 0x3039;
constexpr int kCharType = -1, kByteType = 1, kIntType = 2, kFloatType = 4;

// --- writing ------------------------------------------------------------------------------------

template <typename T>
void Put(std::string* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out->append(bytes, sizeof(T));
}

// One parameter's type, dimensions and data bytes.
struct ParameterValue {
  int type = kIntType;
  std::vector<int> dimensions;
  std::string data;
};

ParameterValue Int16(int value) {
  ParameterValue p{kIntType, {}, {}};
  Put(&p.data, static_cast<int16_t>(value));
  return p;
}
ParameterValue Int16Array(const std::vector<int>& values) {
  ParameterValue p{kIntType, {static_cast<int>(values.size())}, {}};
  for (int v : values) Put(&p.data, static_cast<int16_t>(v));
  return p;
}
ParameterValue Float(float value) {
  ParameterValue p{kFloatType, {}, {}};
  Put(&p.data, value);
  return p;
}
// A character array of `texts.size()` columns, each padded with spaces to the longest text
// (dimensions [length] for one text, [length, count] for several: FORTRAN order).
ParameterValue Text(const std::vector<std::string>& texts, bool as_array) {
  std::size_t length = 1;
  for (const std::string& t : texts) length = std::max(length, t.size());
  ParameterValue p{kCharType, {static_cast<int>(length)}, {}};
  if (as_array) p.dimensions.push_back(static_cast<int>(texts.size()));
  for (const std::string& t : texts) p.data += t + std::string(length - t.size(), ' ');
  return p;
}

class ParameterWriter {
 public:
  void Group(int id, const std::string& name, const std::string& description) {
    Record record;
    record.id = -id;
    record.name = name;
    record.description = description;
    records_.push_back(record);
  }
  void Add(int group_id, const std::string& name, ParameterValue value,
                 const std::string& description = "") {
    Record record;
    record.id = group_id;
    record.name = name;
    record.value = std::move(value);
    record.description = description;
    records_.push_back(record);
  }
  // The records, the last one's offset 0.
  std::string Bytes() const {
    std::string out;
    for (std::size_t r = 0; r < records_.size(); ++r) {
      const Record& record = records_[r];
      std::string body;  // everything after the offset word
      if (record.id > 0) {
        Put(&body, static_cast<int8_t>(record.value.type));
        Put(&body, static_cast<uint8_t>(record.value.dimensions.size()));
        for (int d : record.value.dimensions) Put(&body, static_cast<uint8_t>(d));
        body += record.value.data;
      }
      Put(&body, static_cast<uint8_t>(record.description.size()));
      body += record.description;
      Put(&out, static_cast<int8_t>(record.name.size()));
      Put(&out, static_cast<int8_t>(record.id));
      out += record.name;
      const bool last = r + 1 == records_.size();
      MARKERLESS_REQUIRE(2 + body.size() <= 32767,
                         "C3D parameter {} needs {} bytes; a record holds at most 32765",
                         record.name, body.size());
      Put(&out, static_cast<int16_t>(last ? 0 : 2 + body.size()));
      out += body;
    }
    return out;
  }

 private:
  struct Record {
    int id = 0;  // < 0: a group; > 0: a parameter of group -id
    std::string name, description;
    ParameterValue value;
  };
  std::vector<Record> records_;
};

bool IsPrintableAscii(const std::string& text) {
  return std::all_of(text.begin(), text.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
}

}  // namespace

void WriteC3d(const std::filesystem::path& path, const MarkerTrajectories& trajectories,
              const C3dWriteOptions& options) {
  const std::string name = path.filename().string();
  const double metres_to_unit = options.units == "mm" ? 1000.0 : options.units == "m" ? 1.0 : 0.0;
  MARKERLESS_REQUIRE(metres_to_unit > 0.0, "{}: C3D units '{}' is not mm or m", name,
                     options.units);
  const int num_points = trajectories.NumMarkers();
  const int num_frames = trajectories.NumFrames();
  // One POINT:LABELS array holds 255 labels (its dimensions are bytes); LABELS2 is not written.
  MARKERLESS_REQUIRE(num_points >= 1 && num_points <= 255,
                     "{}: this writer holds 1 to 255 points, not {}", name, num_points);
  MARKERLESS_REQUIRE(num_frames >= 1 && num_frames <= 65535,
                     "{}: {} frames; this writer holds 1 to 65535", name, num_frames);
  MARKERLESS_REQUIRE(options.first_frame_number >= 1 &&
                         options.first_frame_number <= std::numeric_limits<int>::max() - num_frames,
                     "{}: first frame number {} must be >= 1", name, options.first_frame_number);
  for (const std::string* screen : {&options.x_screen, &options.y_screen})
    MARKERLESS_REQUIRE(screen->size() == 2 && (screen->at(0) == '+' || screen->at(0) == '-') &&
                           std::string("XYZ").find(screen->at(1)) != std::string::npos,
                       "{}: POINT:X_SCREEN / Y_SCREEN '{}' is not +X, -X, +Y, -Y, +Z or -Z", name,
                       *screen);
  MARKERLESS_REQUIRE(trajectories.frame_rate_hz > 0.0 && std::isfinite(trajectories.frame_rate_hz),
                     "{}: frame rate {} must be > 0", name, trajectories.frame_rate_hz);
  for (const std::string& label : trajectories.marker_names)
    MARKERLESS_REQUIRE(!label.empty() && label.size() <= 255 && IsPrintableAscii(label),
                       "{}: point label '{}' must be 1 to 255 printable ASCII characters", name,
                       label);
  MARKERLESS_REQUIRE(IsPrintableAscii(options.description) && options.description.size() <= 255,
                     "{}: the point description must be printable ASCII", name);
  double largest = 0.0;
  for (int k = 0; k < num_frames; ++k) {
    const auto& frame = trajectories.positions[k];
    MARKERLESS_REQUIRE(static_cast<int>(frame.size()) == num_points,
                       "{}: frame {} has {} points, expected {}", name, k, frame.size(),
                       num_points);
    for (int m = 0; m < num_points; ++m) {
      const Eigen::Vector3d& p = frame[m];
      const int nan = p.array().isNaN().count();
      MARKERLESS_REQUIRE((nan == 0 && p.allFinite()) || nan == 3,
                         "{}: point {} at frame {} is ({}, {}, {}): each coordinate finite, or all "
                         "three NaN (missing)",
                         name, trajectories.marker_names[m], k, p.x(), p.y(), p.z());
      if (nan == 0) largest = std::max(largest, p.cwiseAbs().maxCoeff() * metres_to_unit);
    }
  }
  MARKERLESS_REQUIRE(largest * 1.0001 < std::numeric_limits<float>::max(),
                     "{}: coordinates up to {} {} do not fit a float", name, largest,
                     options.units);
  // The integer-format scale that would hold the largest coordinate in 32000 steps; never 0.
  const float scale = -static_cast<float>(std::max(largest, 1e-3 * metres_to_unit) / 32000.0);
  const float rate = static_cast<float>(trajectories.frame_rate_hz);
  // Frame numbers: exact in TRIAL:ACTUAL_START_FIELD / END_FIELD (two 16-bit words, low first);
  // the header's 16-bit words 4 and 5 clamp at 65535 (readers are told to ignore them).
  const int first = options.first_frame_number;
  const int last = first + num_frames - 1;

  // Parameters; DATA_START depends on their size, which does not depend on its value.
  auto parameters = [&](int data_start) {
    ParameterWriter writer;
    writer.Group(1, "POINT", "3D points");
    writer.Add(1, "USED", Int16(num_points), "number of points");
    writer.Add(1, "FRAMES", Int16(static_cast<int16_t>(static_cast<uint16_t>(num_frames))),
                     "number of frames");
    writer.Add(1, "DATA_START", Int16(data_start), "first block of the data section");
    writer.Add(1, "SCALE", Float(scale), "negative: floating-point data");
    writer.Add(1, "RATE", Float(rate), "frames per second");
    writer.Add(1, "UNITS", Text({options.units}, false), "unit of the coordinates");
    writer.Add(1, "LABELS", Text(trajectories.marker_names, true), "point names");
    writer.Add(1, "DESCRIPTIONS",
                     Text(std::vector<std::string>(num_points, options.description), true),
                     "point descriptions");
    writer.Add(1, "X_SCREEN", Text({options.x_screen}, false), "axis shown to the right");
    writer.Add(1, "Y_SCREEN", Text({options.y_screen}, false), "axis shown upwards");
    writer.Group(2, "ANALOG", "analog channels (none)");
    writer.Add(2, "USED", Int16(0), "number of analog channels");
    writer.Add(2, "RATE", Float(rate), "analog samples per second");
    writer.Add(2, "GEN_SCALE", Float(1.0f), "general analog scale");
    writer.Group(3, "TRIAL", "frame numbers");
    writer.Add(3, "ACTUAL_START_FIELD", Int16Array({first & 0xffff, first >> 16}),
                     "first frame number, low word first");
    writer.Add(3, "ACTUAL_END_FIELD", Int16Array({last & 0xffff, last >> 16}),
                     "last frame number, low word first");
    writer.Group(4, "MANUFACTURER", "the program that wrote the file");
    writer.Add(4, "COMPANY", Text({"Markerless"}, false));
    writer.Add(4, "SOFTWARE", Text({"markerless"}, false));
    return writer.Bytes();
  };
  const std::size_t parameter_bytes = 4 + parameters(0).size();
  const int parameter_blocks =
      static_cast<int>((parameter_bytes + kBlockBytes - 1) / kBlockBytes);
  MARKERLESS_REQUIRE(parameter_blocks <= 255, "{}: {} points need more parameter blocks than C3D "
                     "holds (255)", name, num_points);
  const int data_start = 2 + parameter_blocks;

  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(data_start) * kBlockBytes +
                16u * num_points * std::max(num_frames, 0));
  // Header block.
  Put(&bytes, uint8_t{2});
  Put(&bytes, kKey);
  Put(&bytes, static_cast<uint16_t>(num_points));
  Put(&bytes, uint16_t{0});  // analog samples per frame (all channels)
  Put(&bytes, static_cast<uint16_t>(std::min(first, 65535)));
  Put(&bytes, static_cast<uint16_t>(std::min(last, 65535)));
  Put(&bytes, uint16_t{0});  // max interpolation gap
  Put(&bytes, scale);
  Put(&bytes, static_cast<uint16_t>(data_start));
  Put(&bytes, uint16_t{0});  // analog samples per 3D frame
  Put(&bytes, rate);
  bytes.resize(2 * (150 - 1), '\0');
  Put(&bytes, static_cast<uint16_t>(kEventLabelKey));
  Put(&bytes, uint16_t{0});  // events
  bytes.resize(kBlockBytes, '\0');
  // Parameter section.
  Put(&bytes, uint8_t{1});
  Put(&bytes, kKey);
  Put(&bytes, static_cast<uint8_t>(parameter_blocks));
  Put(&bytes, static_cast<uint8_t>(kIntel));
  bytes += parameters(data_start);
  bytes.resize(static_cast<std::size_t>(data_start - 1) * kBlockBytes, '\0');
  // Data section.
  for (int k = 0; k < num_frames; ++k) {
    for (const Eigen::Vector3d& p : trajectories.positions[k]) {
      const bool missing = std::isnan(p.x());
      for (int axis = 0; axis < 3; ++axis)
        Put(&bytes, missing ? 0.0f : static_cast<float>(p[axis] * metres_to_unit));
      Put(&bytes, missing ? -1.0f : 0.0f);
    }
  }
  if (bytes.size() % kBlockBytes != 0)
    bytes.resize((bytes.size() / kBlockBytes + 1) * kBlockBytes, '\0');
  WriteFileAtomically(path, [&](std::ostream& out) { out << bytes; }, /*binary=*/true);
}

// --- reading ------------------------------------------------------------------------------------

namespace {

// Reads integers and floats in the file's processor layout.
class C3dBytes {
 public:
  C3dBytes(const std::string& bytes, const std::string& path) : bytes_(bytes), path_(path) {}

  void set_processor(int processor) { processor_ = processor; }
  std::size_t size() const { return bytes_.size(); }

  [[noreturn]] void Fail(const std::string& message) const {
    throw ParseError(path_, 0, message);
  }
  void Need(std::size_t at, std::size_t count, const char* what) const {
    if (at > bytes_.size() || count > bytes_.size() - at)
      Fail(fmt::format("the file ends inside the {} (byte {} of {}; truncated C3D?)", what,
                       at + count, bytes_.size()));
  }
  uint8_t U8(std::size_t at) const {
    Need(at, 1, "file");
    return static_cast<uint8_t>(bytes_[at]);
  }
  int8_t I8(std::size_t at) const { return static_cast<int8_t>(U8(at)); }
  uint16_t U16(std::size_t at) const {
    Need(at, 2, "file");
    const uint16_t a = static_cast<uint8_t>(bytes_[at]), b = static_cast<uint8_t>(bytes_[at + 1]);
    return processor_ == kMips ? static_cast<uint16_t>((a << 8) | b)
                               : static_cast<uint16_t>((b << 8) | a);
  }
  int16_t I16(std::size_t at) const { return static_cast<int16_t>(U16(at)); }
  float F32(std::size_t at) const {
    Need(at, 4, "file");
    uint8_t b[4];
    std::memcpy(b, bytes_.data() + at, 4);
    uint8_t ieee[4];
    if (processor_ == kMips) {
      ieee[0] = b[3], ieee[1] = b[2], ieee[2] = b[1], ieee[3] = b[0];
    } else if (processor_ == kDec) {
      // DEC F-float: the 16-bit halves swapped relative to IEEE little-endian, exponent bias 128
      // instead of 126 relative to the hidden bit, i.e. value = IEEE(bytes) / 4.
      ieee[0] = b[2], ieee[1] = b[3], ieee[2] = b[0], ieee[3] = b[1];
    } else {
      std::memcpy(ieee, b, 4);
    }
    float value;
    std::memcpy(&value, ieee, 4);
    return processor_ == kDec ? value / 4.0f : value;
  }
  std::string Text(std::size_t at, std::size_t count) const {
    Need(at, count, "parameter section");
    return bytes_.substr(at, count);
  }

 private:
  const std::string& bytes_;
  std::string path_;
  int processor_ = kIntel;
};

struct Parameter {
  int type = 0;
  std::vector<int> dimensions;
  std::size_t data_at = 0;  // byte offset of the data
  std::size_t Count() const {
    std::size_t n = 1;
    for (int d : dimensions) n *= static_cast<std::size_t>(d);
    return n;
  }
};

std::string TrimRight(std::string text) {
  while (!text.empty() && (text.back() == ' ' || text.back() == '\0')) text.pop_back();
  return text;
}

std::string Upper(std::string text) {
  for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}

}  // namespace

MarkerTrajectories ReadC3d(const std::filesystem::path& path, C3dFileInfo* info) {
  return ParseC3d(ReadFileToString(path), path.string(), info);
}

MarkerTrajectories ParseC3d(const std::string& bytes, const std::string& path, C3dFileInfo* info) {
  C3dBytes file(bytes, path);
  if (bytes.size() < kBlockBytes) file.Fail("shorter than the 512-byte C3D header");
  if (file.U8(1) != kKey)
    file.Fail(fmt::format("not a C3D file: byte 2 is 0x{:02x}, expected 0x50", file.U8(1)));
  const int parameter_block = file.U8(0);
  if (parameter_block < 2) file.Fail(fmt::format("parameter block {} must be >= 2", parameter_block));
  const std::size_t parameter_at = static_cast<std::size_t>(parameter_block - 1) * kBlockBytes;
  file.Need(parameter_at, 4, "parameter section header");
  const int processor = file.U8(parameter_at + 3);
  if (processor != kIntel && processor != kDec && processor != kMips)
    file.Fail(fmt::format("processor type {} is not 84 (Intel), 85 (DEC) or 86 (MIPS)", processor));
  file.set_processor(processor);
  const std::size_t parameter_end =
      parameter_at + static_cast<std::size_t>(std::max<int>(file.U8(parameter_at + 2), 1)) *
                         kBlockBytes;

  // Walk the group and parameter records.
  std::map<int, std::string> groups;                       // id -> name
  std::map<std::pair<int, std::string>, Parameter> found;  // (group id, name) -> parameter
  std::size_t at = parameter_at + 4;
  while (at + 2 <= std::min(parameter_end, bytes.size())) {
    const int name_length = std::abs(file.I8(at));
    const int id = file.I8(at + 1);
    if (name_length == 0 || id == 0) break;
    const std::string name = Upper(file.Text(at + 2, name_length));
    const std::size_t offset_at = at + 2 + name_length;
    const int offset = file.I16(offset_at);
    if (id < 0) {
      groups[-id] = name;
    } else {
      Parameter parameter;
      parameter.type = file.I8(offset_at + 2);
      if (parameter.type != kCharType && parameter.type != kByteType &&
          parameter.type != kIntType && parameter.type != kFloatType)
        file.Fail(fmt::format("parameter {} has data type {}, not -1, 1, 2 or 4", name,
                              parameter.type));
      const int dims = file.U8(offset_at + 3);
      if (dims > 7) file.Fail(fmt::format("parameter {} has {} dimensions (at most 7)", name, dims));
      for (int d = 0; d < dims; ++d) parameter.dimensions.push_back(file.U8(offset_at + 4 + d));
      parameter.data_at = offset_at + 4 + dims;
      file.Need(parameter.data_at, parameter.Count() * std::abs(parameter.type),
                "parameter section");
      found[{id, name}] = parameter;
    }
    if (offset <= 0) break;
    at = offset_at + static_cast<std::size_t>(offset);
  }
  auto lookup = [&](const std::string& group, const std::string& name) -> const Parameter* {
    for (const auto& [id, group_name] : groups) {
      if (group_name != group) continue;
      const auto it = found.find({id, name});
      if (it != found.end()) return &it->second;
    }
    return nullptr;
  };
  auto require = [&](const std::string& group, const std::string& name) -> const Parameter& {
    const Parameter* parameter = lookup(group, name);
    if (parameter == nullptr) file.Fail(fmt::format("no {}:{} parameter", group, name));
    return *parameter;
  };
  auto number = [&](const Parameter& p, std::size_t index) -> double {
    if (index >= p.Count()) file.Fail("a numeric parameter has too few values");
    switch (p.type) {
      case kIntType: return file.I16(p.data_at + 2 * index);
      case kFloatType: return file.F32(p.data_at + 4 * index);
      case kByteType: return file.U8(p.data_at + index);
      default: file.Fail("a numeric parameter holds characters");
    }
  };
  // Character array columns (dimensions [length, count...]).
  auto texts = [&](const Parameter& p) {
    std::vector<std::string> out;
    if (p.type != kCharType || p.dimensions.empty()) return out;
    const std::size_t length = p.dimensions[0];
    for (std::size_t i = 0; length > 0 && i < p.Count() / length; ++i)
      out.push_back(TrimRight(file.Text(p.data_at + i * length, length)));
    return out;
  };

  // A count: a whole number 0..65535 (16-bit integers are read unsigned, as C3D writers store
  // counts over 32767 in them).
  auto count = [&](const Parameter& p, const char* what) -> int {
    if (p.Count() < 1) file.Fail(fmt::format("{} holds no value", what));
    const double value = p.type == kIntType ? file.U16(p.data_at) : number(p, 0);
    if (!(value >= 0.0 && value <= 65535.0) || value != std::floor(value))
      file.Fail(fmt::format("{} is {}, not a count 0..65535", what, value));
    return static_cast<int>(value);
  };
  MarkerTrajectories result;
  const int num_points = count(require("POINT", "USED"), "POINT:USED");
  int num_frames = file.U16(2 * 4) - file.U16(2 * 3) + 1;  // header words 5 - 4 + 1
  if (const Parameter* frames = lookup("POINT", "FRAMES")) num_frames = count(*frames, "POINT:FRAMES");
  if (num_frames < 0)
    file.Fail(fmt::format("the header's last frame {} is before its first {}", file.U16(2 * 4),
                          file.U16(2 * 3)));
  if (num_points == 0) num_frames = 0;
  const double scale = number(require("POINT", "SCALE"), 0);
  result.frame_rate_hz = number(require("POINT", "RATE"), 0);
  if (!(result.frame_rate_hz > 0.0) || !std::isfinite(result.frame_rate_hz))
    file.Fail(fmt::format("POINT:RATE {} must be > 0", result.frame_rate_hz));
  int data_start = file.U16(2 * 8);
  if (const Parameter* start = lookup("POINT", "DATA_START"))
    data_start = count(*start, "POINT:DATA_START");
  if (data_start < 2) file.Fail(fmt::format("POINT:DATA_START {} must be >= 2", data_start));
  std::vector<std::string> units = {"mm"};
  if (const Parameter* p = lookup("POINT", "UNITS")) units = texts(*p);
  result.units = units.empty() ? "" : units[0];
  const std::string lower_units = [&] {
    std::string u = result.units;
    for (char& c : u) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return u;
  }();
  const double to_metres = lower_units == "mm" ? 0.001 : lower_units == "cm" ? 0.01
                           : lower_units == "m"  ? 1.0 : 0.0;
  if (to_metres == 0.0)
    file.Fail(fmt::format("POINT:UNITS '{}' is not mm, cm or m", result.units));
  std::vector<std::string> labels = texts(require("POINT", "LABELS"));
  if (const Parameter* more = lookup("POINT", "LABELS2")) {
    const auto extra = texts(*more);
    labels.insert(labels.end(), extra.begin(), extra.end());
  }
  if (static_cast<int>(labels.size()) < num_points)
    file.Fail(fmt::format("POINT:LABELS has {} labels for {} points", labels.size(), num_points));
  labels.resize(num_points);
  result.marker_names = labels;

  const bool float_data = scale < 0.0;
  const int analog_per_frame = file.U16(2 * 2);  // header word 3
  const std::size_t word_bytes = float_data ? 4 : 2;
  const std::size_t frame_bytes = word_bytes * (4 * static_cast<std::size_t>(num_points) +
                                                static_cast<std::size_t>(analog_per_frame));
  const std::size_t data_at = static_cast<std::size_t>(data_start - 1) * kBlockBytes;
  file.Need(data_at, frame_bytes * static_cast<std::size_t>(num_frames), "data section");
  result.positions.resize(num_frames);
  result.times_s.resize(num_frames);
  for (int k = 0; k < num_frames; ++k) {
    result.times_s[k] = k / result.frame_rate_hz;
    std::vector<Eigen::Vector3d>& frame = result.positions[k];
    frame.resize(num_points);
    const std::size_t frame_at = data_at + frame_bytes * k;
    for (int m = 0; m < num_points; ++m) {
      const std::size_t point_at = frame_at + word_bytes * 4 * m;
      double values[4];
      for (int w = 0; w < 4; ++w) {
        values[w] = float_data ? file.F32(point_at + 4 * w) : file.I16(point_at + 2 * w);
      }
      // The residual word (a float holding a 16-bit integer in float files): negative = invalid.
      // NaN counts as invalid too.
      const bool missing = !(values[3] >= 0.0);
      const double unit_scale = float_data ? 1.0 : scale;
      if (missing) {
        frame[m].setConstant(std::numeric_limits<double>::quiet_NaN());
      } else {
        frame[m] = Eigen::Vector3d(values[0], values[1], values[2]) * (unit_scale * to_metres);
      }
      if (!missing && !frame[m].allFinite())
        file.Fail(fmt::format("point {} at frame {} is not finite", labels[m], k));
    }
  }
  if (info != nullptr) {
    info->processor = processor;
    info->float_data = float_data;
    info->scale = scale;
    info->first_frame_number = file.U16(2 * 3);
    const Parameter* x_screen = lookup("POINT", "X_SCREEN");
    const Parameter* y_screen = lookup("POINT", "Y_SCREEN");
    info->x_screen = x_screen && !texts(*x_screen).empty() ? texts(*x_screen)[0] : "";
    info->y_screen = y_screen && !texts(*y_screen).empty() ? texts(*y_screen)[0] : "";
  }
  return result;
}

}  // namespace markerless
