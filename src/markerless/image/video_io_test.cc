#include "markerless/image/video_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

// A smooth frame (compresses well) whose content depends on the frame index: a colour gradient,
// a bright square moving with k, and a block whose grey level encodes k.
RgbImage SyntheticFrame(int width, int height, int k) {
  RgbImage image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at(x, y, 0) = static_cast<std::uint8_t>(40 + 160 * x / width);
      image.at(x, y, 1) = static_cast<std::uint8_t>(30 + 150 * y / height);
      image.at(x, y, 2) = static_cast<std::uint8_t>(200 - 100 * x / width);
    }
  }
  const int x0 = (8 * k) % (width - 24), y0 = 8 + (4 * k) % (height - 40);
  for (int y = y0; y < y0 + 16; ++y)
    for (int x = x0; x < x0 + 16; ++x) {
      image.at(x, y, 0) = 250;
      image.at(x, y, 1) = 250;
      image.at(x, y, 2) = 20;  // yellow: checks the RGB (not BGR) order
    }
  for (int y = height - 16; y < height; ++y)
    for (int x = 0; x < 32; ++x)
      for (int c = 0; c < 3; ++c) image.at(x, y, c) = static_cast<std::uint8_t>(10 + 20 * k);
  return image;
}

double MeanAbsDifference(const RgbImage& a, const RgbImage& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  if (a.data.size() != b.data.size() || a.data.empty()) return 1e9;
  double sum = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) sum += std::abs(int(a.data[i]) - int(b.data[i]));
  return sum / static_cast<double>(a.data.size());
}

class VideoRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(VideoRoundTrip, WriteReadSeek) {
  const std::filesystem::path path = testing::MakeTempDir() / ("clip" + GetParam());
  const int width = 160, height = 96, num_frames = 12;
  std::vector<RgbImage> written;
  {
    VideoWriter writer(path, 25.0, width, height);
    for (int k = 0; k < num_frames; ++k) {
      written.push_back(SyntheticFrame(width, height, k));
      writer.Write(written.back());
    }
    EXPECT_EQ(writer.frames_written(), num_frames);
    writer.Close();
    EXPECT_THROW(writer.Write(written[0]), InvalidInputError);
  }
  VideoReader reader(path);
  EXPECT_EQ(reader.width(), width);
  EXPECT_EQ(reader.height(), height);
  EXPECT_NEAR(reader.frame_rate_hz(), 25.0, 1e-6);
  EXPECT_EQ(reader.frame_count(), num_frames);
  std::vector<RgbImage> decoded;
  RgbImage frame;
  while (reader.Read(&frame)) {
    EXPECT_EQ(reader.position(), static_cast<std::int64_t>(decoded.size()) + 1);
    decoded.push_back(frame);
  }
  ASSERT_EQ(static_cast<int>(decoded.size()), num_frames);
  EXPECT_FALSE(reader.Read(&frame));
  if (GetParam() == ".mkv") {  // FFV1 is lossless
    for (int k = 0; k < num_frames; ++k) EXPECT_EQ(decoded[k], written[k]) << "frame " << k;
  }
  for (int k = 0; k < num_frames; ++k) {
    // Lossy codecs: the mean error is a few levels; the frame-coded block and the yellow square
    // must come back in the right channels.
    EXPECT_LT(MeanAbsDifference(decoded[k], written[k]), 6.0) << "frame " << k;
    EXPECT_NEAR(decoded[k].at(16, height - 8, 1), 10 + 20 * k, 8) << "frame " << k;
    const int x0 = (8 * k) % (width - 24), y0 = 8 + (4 * k) % (height - 40);
    EXPECT_GT(decoded[k].at(x0 + 8, y0 + 8, 0), 200) << "red of yellow, frame " << k;
    EXPECT_LT(decoded[k].at(x0 + 8, y0 + 8, 2), 80) << "blue of yellow, frame " << k;
    // Each decoded frame is closer to its own source than to its neighbours.
    if (k > 0) {
      EXPECT_LT(MeanAbsDifference(decoded[k], written[k]),
                MeanAbsDifference(decoded[k], written[k - 1]));
    }
  }
  // Seek is exact: forwards, backwards, to the start, repeated.
  for (const int k : {5, 9, 2, 0, 11, 11, 3, 7}) {
    reader.Seek(k);
    EXPECT_EQ(reader.position(), k);
    ASSERT_TRUE(reader.Read(&frame)) << "after Seek(" << k << ")";
    EXPECT_EQ(frame, decoded[k]) << "Seek(" << k << ")";
  }
  reader.Seek(num_frames + 3);
  EXPECT_FALSE(reader.Read(&frame));
  EXPECT_THROW(reader.Seek(-1), InvalidInputError);
  // A moved reader keeps decoding where it was.
  reader.Seek(4);
  VideoReader moved(std::move(reader));
  ASSERT_TRUE(moved.Read(&frame));
  EXPECT_EQ(frame, decoded[4]);
}

INSTANTIATE_TEST_SUITE_P(Containers, VideoRoundTrip, ::testing::Values(".avi", ".mp4", ".mkv"),
                         [](const auto& info) { return info.param.substr(1); });

TEST(VideoWriter, RejectsBadArguments) {
  const std::filesystem::path dir = testing::MakeTempDir();
  EXPECT_THROW(VideoWriter(dir / "a.webm", 25, 64, 48), InvalidInputError);
  EXPECT_THROW(VideoWriter(dir / "a.avi", 0, 64, 48), InvalidInputError);
  EXPECT_THROW(VideoWriter(dir / "a.avi", 25, 0, 48), InvalidInputError);
  try {
    VideoWriter(dir / "no_such_folder" / "a.avi", 25, 64, 48);
    ADD_FAILURE() << "opened a video in a missing folder";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("no_such_folder"));
  }
  VideoWriter writer(dir / "b.avi", 25, 64, 48);
  EXPECT_THROW(writer.Write(RgbImage(64, 40)), InvalidInputError);
  RgbImage inconsistent(64, 48);
  inconsistent.data.pop_back();
  EXPECT_THROW(writer.Write(inconsistent), InvalidInputError);
}

TEST(VideoReader, MissingFileIsIoErrorNamingIt) {
  const std::filesystem::path path = testing::MakeTempDir() / "missing.mp4";
  try {
    VideoReader reader(path);
    ADD_FAILURE() << "opened a missing file";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr(path.string()));
  }
}

TEST(VideoReader, GarbageFileIsIoErrorNamingIt) {
  const std::filesystem::path dir = testing::MakeTempDir();
  RandomStream random(7, 0);
  for (const char* name : {"garbage.mp4", "garbage.avi", "empty.mp4"}) {
    const std::filesystem::path path = dir / name;
    const bool empty = std::string(name) == "empty.mp4";
    WriteFileAtomically(
        path,
        [&](std::ostream& out) {
          for (int i = 0; !empty && i < 20000; ++i)
            out.put(static_cast<char>(random.Bits() & 0xff));
        },
        true);
    try {
      VideoReader reader(path);
      ADD_FAILURE() << "opened " << name;
    } catch (const IoError& error) {
      EXPECT_THAT(error.what(), HasSubstr(path.string()));
    }
  }
}

TEST(VideoReader, RealVideoDecodes) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path path = testing::SharedDataFile("sports2d/demo.mp4");
  VideoReader reader(path);
  EXPECT_EQ(reader.width(), 1768);
  EXPECT_EQ(reader.height(), 994);
  EXPECT_GT(reader.frame_rate_hz(), 0);
  EXPECT_EQ(reader.frame_count(), 230);
  RgbImage frame, frame100;
  std::int64_t count = 0;
  double previous_mean = -1;
  int changed = 0;
  while (reader.Read(&frame)) {
    ASSERT_EQ(frame.width, 1768);
    ASSERT_EQ(frame.height, 994);
    double mean = 0;
    for (std::size_t i = 0; i < frame.data.size(); i += 97) mean += frame.data[i];
    if (previous_mean >= 0 && mean != previous_mean) ++changed;
    previous_mean = mean;
    if (count == 100) frame100 = frame;
    ++count;
  }
  EXPECT_EQ(count, 230);
  EXPECT_GT(changed, 200);  // real footage: consecutive frames differ
  reader.Seek(100);
  ASSERT_TRUE(reader.Read(&frame));
  EXPECT_EQ(frame, frame100);
}

TEST(VideoReader, TruncatedRealVideoFailsCleanly) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::string bytes = ReadFileToString(testing::SharedDataFile("sports2d/demo.mp4"));
  const std::filesystem::path dir = testing::MakeTempDir();
  for (const double fraction : {0.001, 0.01, 0.3, 0.7}) {
    const std::filesystem::path path = dir / ("cut" + std::to_string(fraction) + ".mp4");
    const std::size_t size = static_cast<std::size_t>(fraction * bytes.size());
    WriteFileAtomically(
        path, [&](std::ostream& out) { out.write(bytes.data(), size); }, true);
    // Either it does not open (IoError naming the file) or it decodes fewer frames; never a crash.
    try {
      VideoReader reader(path);
      RgbImage frame;
      std::int64_t count = 0;
      while (reader.Read(&frame) && count < 1000) ++count;
      EXPECT_LE(count, 230);
    } catch (const IoError& error) {
      EXPECT_THAT(error.what(), HasSubstr(path.string()));
    }
  }
}

}  // namespace
}  // namespace markerless
