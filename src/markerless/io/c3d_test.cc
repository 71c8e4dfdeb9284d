#include "markerless/io/c3d.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Three points, four frames, one point missing in frame 2; metres.
MarkerTrajectories Sample() {
  MarkerTrajectories t;
  t.frame_rate_hz = 60;
  t.marker_names = {"pelvis", "l_wrist", "r_ankle"};
  for (int k = 0; k < 4; ++k) {
    std::vector<Eigen::Vector3d> frame;
    for (int m = 0; m < 3; ++m)
      frame.emplace_back(0.1 * m + 0.001 * k, 1.0 - 0.3 * m, -0.25 + 0.0123456 * k);
    if (k == 2) frame[1].setConstant(std::nan(""));
    t.positions.push_back(frame);
  }
  return t;
}

// --- An independent reading of the bytes, straight from the C3D User Guide ----------------------

uint16_t Word(const std::string& b, int word) {  // 1-based 16-bit word, little-endian
  return static_cast<uint16_t>(static_cast<uint8_t>(b[2 * (word - 1)]) |
                               (static_cast<uint8_t>(b[2 * (word - 1) + 1]) << 8));
}
float FloatAt(const std::string& b, std::size_t at) {
  float f;
  std::memcpy(&f, b.data() + at, 4);
  return f;
}
int16_t Int16At(const std::string& b, std::size_t at) {
  int16_t v;
  std::memcpy(&v, b.data() + at, 2);
  return v;
}

struct RawParameter {
  int type = 0;
  std::vector<int> dims;
  std::string data;
  std::string description;
};

// Walks the group / parameter records: name length, id, name, offset (from the offset word to
// the next record), then for parameters type, dimension count, dimensions, data; description.
std::map<std::string, RawParameter> WalkParameters(const std::string& b, std::vector<std::string>* groups) {
  std::map<int, std::string> group_names;
  std::vector<std::pair<int, std::pair<std::string, RawParameter>>> pending;
  std::size_t at = 512 + 4;
  while (true) {
    const int name_length = std::abs(static_cast<int8_t>(b.at(at)));
    const int id = static_cast<int8_t>(b.at(at + 1));
    const std::string name = b.substr(at + 2, name_length);
    const std::size_t offset_at = at + 2 + name_length;
    const int offset = Int16At(b, offset_at);
    std::size_t p = offset_at + 2;
    if (id < 0) {
      group_names[-id] = name;
      groups->push_back(name);
      const int description_length = static_cast<uint8_t>(b.at(p));
      EXPECT_EQ(offset, offset == 0 ? 0 : 3 + description_length) << name;
    } else {
      RawParameter parameter;
      parameter.type = static_cast<int8_t>(b.at(p));
      const int dims = static_cast<uint8_t>(b.at(p + 1));
      std::size_t count = 1;
      for (int d = 0; d < dims; ++d) {
        parameter.dims.push_back(static_cast<uint8_t>(b.at(p + 2 + d)));
        count *= parameter.dims.back();
      }
      p += 2 + dims;
      parameter.data = b.substr(p, count * std::abs(parameter.type));
      p += parameter.data.size();
      const int description_length = static_cast<uint8_t>(b.at(p));
      parameter.description = b.substr(p + 1, description_length);
      if (offset != 0) {
        EXPECT_EQ(offset_at + offset, p + 1 + description_length) << name;
      }
      pending.push_back({id, {name, parameter}});
    }
    if (offset == 0) break;
    at = offset_at + offset;
  }
  std::map<std::string, RawParameter> parameters;
  for (const auto& [id, entry] : pending) parameters[group_names.at(id) + ":" + entry.first] = entry.second;
  return parameters;
}

TEST(C3d, WritesTheSpecificationsLayoutFieldByField) {
  const fs::path path = testing::MakeTempDir() / "points.c3d";
  C3dWriteOptions options;
  options.first_frame_number = 11;
  options.description = "tracked joint";
  WriteC3d(path, Sample(), options);
  const std::string b = ReadFileToString(path);
  ASSERT_EQ(b.size() % 512, 0u);

  // Header (words 1-12, 150-151).
  EXPECT_EQ(static_cast<uint8_t>(b[0]), 2);     // parameter section starts at block 2
  EXPECT_EQ(static_cast<uint8_t>(b[1]), 0x50);  // key
  EXPECT_EQ(Word(b, 2), 3);                     // points
  EXPECT_EQ(Word(b, 3), 0);                     // analog measurements per frame
  EXPECT_EQ(Word(b, 4), 11);                    // first frame
  EXPECT_EQ(Word(b, 5), 14);                    // last frame
  const float header_scale = FloatAt(b, 12);    // words 7-8
  EXPECT_LT(header_scale, 0.0f);                // floating-point data
  EXPECT_NEAR(-header_scale, 1000.0 / 32000.0, 1e-6);  // largest |coordinate| 1000 mm
  const int data_start = Word(b, 9);
  EXPECT_EQ(Word(b, 10), 0);                    // analog samples per frame
  EXPECT_EQ(FloatAt(b, 20), 60.0f);             // words 11-12: frame rate
  EXPECT_EQ(Word(b, 150), 0x3039);
  EXPECT_EQ(Word(b, 151), 0);                   // events

  // Parameter section header.
  EXPECT_EQ(static_cast<uint8_t>(b[512 + 1]), 0x50);
  const int blocks = static_cast<uint8_t>(b[512 + 2]);
  EXPECT_EQ(static_cast<uint8_t>(b[512 + 3]), 84);  // Intel
  EXPECT_EQ(data_start, 2 + blocks);

  std::vector<std::string> groups;
  const auto parameters = WalkParameters(b, &groups);
  EXPECT_EQ(groups, (std::vector<std::string>{"POINT", "ANALOG", "TRIAL", "MANUFACTURER"}));
  auto int16 = [&](const std::string& key) {
    const RawParameter& p = parameters.at(key);
    EXPECT_EQ(p.type, 2) << key;
    EXPECT_TRUE(p.dims.empty()) << key;
    return Int16At(p.data, 0);
  };
  auto real = [&](const std::string& key) {
    const RawParameter& p = parameters.at(key);
    EXPECT_EQ(p.type, 4) << key;
    return FloatAt(p.data, 0);
  };
  EXPECT_EQ(int16("POINT:USED"), 3);
  EXPECT_EQ(int16("POINT:FRAMES"), 4);
  EXPECT_EQ(int16("POINT:DATA_START"), data_start);
  EXPECT_EQ(real("POINT:SCALE"), header_scale);
  EXPECT_EQ(real("POINT:RATE"), 60.0f);
  EXPECT_EQ(int16("ANALOG:USED"), 0);
  const RawParameter& units = parameters.at("POINT:UNITS");
  EXPECT_EQ(units.type, -1);
  EXPECT_EQ(units.data, "mm");
  const RawParameter& labels = parameters.at("POINT:LABELS");
  EXPECT_EQ(labels.type, -1);
  ASSERT_EQ(labels.dims, (std::vector<int>{7, 3}));  // FORTRAN order: length, then count
  EXPECT_EQ(labels.data, "pelvis l_wristr_ankle");
  EXPECT_EQ(parameters.at("POINT:DESCRIPTIONS").dims, (std::vector<int>{13, 3}));
  EXPECT_EQ(parameters.at("POINT:Y_SCREEN").data, "+Z");
  const RawParameter& start = parameters.at("TRIAL:ACTUAL_START_FIELD");
  EXPECT_EQ(Int16At(start.data, 0), 11);
  EXPECT_EQ(Int16At(parameters.at("TRIAL:ACTUAL_END_FIELD").data, 0), 14);

  // Data: per frame, per point X Y Z residual as floats, mm.
  const std::size_t data = static_cast<std::size_t>(data_start - 1) * 512;
  const MarkerTrajectories sample = Sample();
  for (int k = 0; k < 4; ++k)
    for (int m = 0; m < 3; ++m) {
      const std::size_t at = data + 16 * (3 * k + m);
      const float residual = FloatAt(b, at + 12);
      if (k == 2 && m == 1) {
        EXPECT_EQ(residual, -1.0f);  // missing
        EXPECT_EQ(FloatAt(b, at), 0.0f);
        continue;
      }
      EXPECT_EQ(residual, 0.0f);  // computed point
      for (int axis = 0; axis < 3; ++axis)
        EXPECT_EQ(FloatAt(b, at + 4 * axis), static_cast<float>(sample.positions[k][m][axis] * 1000));
    }
}

TEST(C3d, ReadsBackWhatItWrites) {
  const fs::path path = testing::MakeTempDir() / "points.c3d";
  WriteC3d(path, Sample());
  C3dFileInfo info;
  const MarkerTrajectories read = ReadC3d(path, &info);
  EXPECT_EQ(info.processor, 84);
  EXPECT_TRUE(info.float_data);
  EXPECT_EQ(info.first_frame_number, 1);
  EXPECT_EQ(read.marker_names, Sample().marker_names);
  EXPECT_EQ(read.units, "mm");
  EXPECT_EQ(read.frame_rate_hz, 60);
  ASSERT_EQ(read.NumFrames(), 4);
  for (int k = 0; k < 4; ++k)
    for (int m = 0; m < 3; ++m) {
      if (k == 2 && m == 1) {
        EXPECT_TRUE(read.positions[k][m].array().isNaN().all());
        continue;
      }
      EXPECT_LE((read.positions[k][m] - Sample().positions[k][m]).norm(), 1e-6);
    }
}

// A minimal file built by hand in another processor's layout: integer data, 2 points, 2 frames.
std::string HandBuiltFile(int processor) {
  const bool big = processor == 86;
  auto put16 = [&](std::string* s, int value) {
    const auto v = static_cast<uint16_t>(value);
    if (big) { s->push_back(static_cast<char>(v >> 8)); s->push_back(static_cast<char>(v & 0xff)); }
    else { s->push_back(static_cast<char>(v & 0xff)); s->push_back(static_cast<char>(v >> 8)); }
  };
  auto put_float = [&](std::string* s, float value) {
    uint8_t ieee[4];
    std::memcpy(ieee, &value, 4);  // little-endian IEEE on this host
    if (processor == 85) {  // DEC: IEEE * 4, 16-bit halves swapped
      const float scaled = value * 4.0f;
      std::memcpy(ieee, &scaled, 4);
      const uint8_t dec[4] = {ieee[2], ieee[3], ieee[0], ieee[1]};
      s->append(reinterpret_cast<const char*>(dec), 4);
    } else if (big) {
      const uint8_t be[4] = {ieee[3], ieee[2], ieee[1], ieee[0]};
      s->append(reinterpret_cast<const char*>(be), 4);
    } else {
      s->append(reinterpret_cast<const char*>(ieee), 4);
    }
  };
  std::string b;
  b.push_back(2);
  b.push_back(0x50);
  b.resize(512, '\0');
  b += std::string{1, 0x50, 1, static_cast<char>(processor)};
  auto group = [&](int id, const std::string& name) {
    b.push_back(static_cast<char>(name.size()));
    b.push_back(static_cast<char>(-id));
    b += name;
    put16(&b, 3);
    b.push_back(0);
  };
  auto parameter = [&](int id, const std::string& name, int type, std::vector<int> dims,
                       const std::string& data, bool last = false) {
    b.push_back(static_cast<char>(name.size()));
    b.push_back(static_cast<char>(id));
    b += name;
    put16(&b, last ? 0 : static_cast<int>(2 + 2 + dims.size() + data.size() + 1));
    b.push_back(static_cast<char>(type));
    b.push_back(static_cast<char>(dims.size()));
    for (int d : dims) b.push_back(static_cast<char>(d));
    b += data;
    b.push_back(0);
  };
  std::string used, frames, start, scale, rate;
  put16(&used, 2);
  put16(&frames, 2);
  put16(&start, 3);
  put_float(&scale, 0.5f);  // integer data: coordinate = word * 0.5 mm
  put_float(&rate, 100.0f);
  group(1, "POINT");
  parameter(1, "USED", 2, {}, used);
  parameter(1, "FRAMES", 2, {}, frames);
  parameter(1, "DATA_START", 2, {}, start);
  parameter(1, "SCALE", 4, {}, scale);
  parameter(1, "RATE", 4, {}, rate);
  parameter(1, "UNITS", -1, {2}, "mm");
  parameter(1, "LABELS", -1, {4, 2}, "HEADTOE ", /*last=*/true);
  b.resize(1024, '\0');
  // Frame 0: HEAD (10, 20, 30), TOE (-2, 0, 4); frame 1: HEAD missing, TOE (6, 8, 10). In words.
  for (int v : {20, 40, 60, 0, -4, 0, 8, 0, 0, 0, 0, -1, 12, 16, 20, 0}) put16(&b, v);
  b.resize(1536, '\0');
  return b;
}

TEST(C3d, ReadsIntelDecAndMipsLayoutsAndIntegerData) {
  for (int processor : {84, 85, 86}) {
    SCOPED_TRACE(processor);
    C3dFileInfo info;
    const MarkerTrajectories read = ParseC3d(HandBuiltFile(processor), "hand.c3d", &info);
    EXPECT_EQ(info.processor, processor);
    EXPECT_FALSE(info.float_data);
    EXPECT_FLOAT_EQ(info.scale, 0.5);
    EXPECT_EQ(read.frame_rate_hz, 100);
    EXPECT_EQ(read.marker_names, (std::vector<std::string>{"HEAD", "TOE"}));
    ASSERT_EQ(read.NumFrames(), 2);
    EXPECT_TRUE(read.positions[0][0].isApprox(Eigen::Vector3d(0.010, 0.020, 0.030), 1e-12));
    EXPECT_TRUE(read.positions[0][1].isApprox(Eigen::Vector3d(-0.002, 0, 0.004), 1e-12));
    EXPECT_TRUE(read.positions[1][0].array().isNaN().all());
    EXPECT_TRUE(read.positions[1][1].isApprox(Eigen::Vector3d(0.006, 0.008, 0.010), 1e-12));
  }
}

std::string ParseFailure(const std::string& bytes) {
  try {
    ParseC3d(bytes, "bad.c3d");
  } catch (const ParseError& error) {
    EXPECT_EQ(error.path(), "bad.c3d");
    return error.what();
  }
  ADD_FAILURE() << "no ParseError";
  return "";
}

TEST(C3d, MalformedFilesGetClearMessages) {
  const std::string good = HandBuiltFile(84);
  EXPECT_THAT(ParseFailure(good.substr(0, 100)), HasSubstr("shorter than the 512-byte"));
  std::string bad_key = good;
  bad_key[1] = 0x51;
  EXPECT_THAT(ParseFailure(bad_key), HasSubstr("not a C3D file"));
  std::string bad_processor = good;
  bad_processor[512 + 3] = 99;
  EXPECT_THAT(ParseFailure(bad_processor), HasSubstr("processor type 99"));
  EXPECT_THAT(ParseFailure(good.substr(0, 1024 + 20)), HasSubstr("data section"));
  std::string no_labels = good;
  const std::size_t at = no_labels.find("LABELS");
  ASSERT_NE(at, std::string::npos);
  no_labels.replace(at, 6, "LABELZ");
  EXPECT_THAT(ParseFailure(no_labels), HasSubstr("no POINT:LABELS"));
  // Arbitrary truncations and byte flips: a ParseError or a result, never a crash.
  for (std::size_t size = 0; size < good.size(); size += 37) {
    try { ParseC3d(good.substr(0, size), "cut.c3d"); } catch (const ParseError&) {}
  }
  for (std::size_t i = 512; i < 1100; ++i) {
    std::string flipped = good;
    flipped[i] = static_cast<char>(flipped[i] ^ 0x5a);
    try { ParseC3d(flipped, "flip.c3d"); } catch (const ParseError&) {}
  }
}

TEST(C3d, WriteRefusesBadInputBeforeWriting) {
  const fs::path dir = testing::MakeTempDir();
  MarkerTrajectories t = Sample();
  t.positions[1][0].x() = INFINITY;
  EXPECT_THROW(WriteC3d(dir / "a.c3d", t), InvalidInputError);
  t = Sample();
  t.positions[1][0].y() = std::nan("");
  EXPECT_THROW(WriteC3d(dir / "a.c3d", t), InvalidInputError);
  t = Sample();
  t.marker_names[0] = "";
  EXPECT_THROW(WriteC3d(dir / "a.c3d", t), InvalidInputError);
  t = Sample();
  t.frame_rate_hz = 0;
  EXPECT_THROW(WriteC3d(dir / "a.c3d", t), InvalidInputError);
  C3dWriteOptions cm;
  cm.units = "inch";
  EXPECT_THROW(WriteC3d(dir / "a.c3d", Sample(), cm), InvalidInputError);
  EXPECT_FALSE(fs::exists(dir / "a.c3d"));
}

}  // namespace
}  // namespace markerless
