#include "markerless/image/image_io.h"

#include <gtest/gtest.h>

#include <fstream>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

template <typename ImageT>
ImageT RandomImage(int width, int height, RandomStream* random) {
  ImageT image(width, height);
  for (auto& value : image.data) value = static_cast<uint8_t>(random->Index(256));
  return image;
}

void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// Runs `read` and expects an error of type E whose message names `path`.
template <typename E, typename Read>
void ExpectErrorNamingFile(const std::filesystem::path& path, Read read) {
  try {
    read();
    ADD_FAILURE() << "no error reading " << path;
  } catch (const E& error) {
    EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
  }
}

TEST(ImageIo, RgbPngRoundTripsThroughAFile) {
  const auto dir = testing::MakeTempDir();
  RandomStream random(21);
  for (auto [width, height] : {std::pair{1, 1}, std::pair{17, 5}, std::pair{640, 480}}) {
    const RgbImage image = RandomImage<RgbImage>(width, height, &random);
    const auto path = dir / "rgb.png";
    WritePng(path, image);
    EXPECT_EQ(ReadImageRgb(path), image);
    // Channel order survives: a pure red image reads back red (R first, not OpenCV's BGR).
    RgbImage red(3, 2);
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) red.at(x, y, 0) = 255;
    WritePng(path, red);
    const RgbImage back = ReadImageRgb(path);
    EXPECT_EQ(back.at(1, 1, 0), 255);
    EXPECT_EQ(back.at(1, 1, 2), 0);
  }
  // The file is a real PNG.
  EXPECT_EQ(ReadFileToString(dir / "rgb.png").substr(1, 3), "PNG");
  // No temporary files are left beside the output.
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
}

TEST(ImageIo, GrayPngRoundTripsAndConvertsBetweenChannels) {
  const auto dir = testing::MakeTempDir();
  RandomStream random(22);
  const GrayImage gray = RandomImage<GrayImage>(33, 21, &random);
  WritePng(dir / "gray.png", gray);
  EXPECT_EQ(ReadImageGray(dir / "gray.png"), gray);
  // A grey file read as RGB replicates the channel.
  const RgbImage rgb = ReadImageRgb(dir / "gray.png");
  ASSERT_EQ(rgb.width, 33);
  ASSERT_EQ(rgb.height, 21);
  for (int y = 0; y < 21; ++y)
    for (int x = 0; x < 33; ++x)
      for (int c = 0; c < 3; ++c) ASSERT_EQ(rgb.at(x, y, c), gray.at(x, y));
  // An RGB file read as grey gives the luma 0.299 R + 0.587 G + 0.114 B.
  const RgbImage colour = RandomImage<RgbImage>(20, 10, &random);
  WritePng(dir / "colour.png", colour);
  const GrayImage luma = ReadImageGray(dir / "colour.png");
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 20; ++x) {
      const double expected =
          0.299 * colour.at(x, y, 0) + 0.587 * colour.at(x, y, 1) + 0.114 * colour.at(x, y, 2);
      ASSERT_NEAR(luma.at(x, y), expected, 1.0);
    }
  }
}

TEST(ImageIo, MissingOrUndecodableFilesThrowErrorsNamingTheFile) {
  const auto dir = testing::MakeTempDir();
  ExpectErrorNamingFile<IoError>(dir / "missing.png", [&] { ReadImageRgb(dir / "missing.png"); });
  ExpectErrorNamingFile<IoError>(dir / "missing.png", [&] { ReadImageGray(dir / "missing.png"); });
  WriteBytes(dir / "empty.png", "");
  ExpectErrorNamingFile<ParseError>(dir / "empty.png", [&] { ReadImageRgb(dir / "empty.png"); });
  WriteBytes(dir / "text.png", "this is not an image\n");
  ExpectErrorNamingFile<ParseError>(dir / "text.png", [&] { ReadImageGray(dir / "text.png"); });
  ExpectErrorNamingFile<IoError>(dir, [&] { ReadImageRgb(dir); });  // a folder
}

TEST(ImageIo, TruncatedAndRandomBytesNeverCrash) {
  const auto dir = testing::MakeTempDir();
  RandomStream random(23);
  const RgbImage image = RandomImage<RgbImage>(64, 48, &random);
  WritePng(dir / "full.png", image);
  const std::string bytes = ReadFileToString(dir / "full.png");
  int rejected = 0, tried = 0;
  for (std::size_t length = 0; length < bytes.size(); length += 97) {
    WriteBytes(dir / "cut.png", bytes.substr(0, length));
    ++tried;
    try {
      const RgbImage partial = ReadImageRgb(dir / "cut.png");
      EXPECT_TRUE(partial.IsConsistent());  // a decoder may return what it got
    } catch (const ParseError& error) {
      ++rejected;
      EXPECT_NE(std::string(error.what()).find("cut.png"), std::string::npos);
    }
  }
  EXPECT_GT(rejected, tried / 2);
  for (int trial = 0; trial < 50; ++trial) {
    std::string garbage(1 + random.Index(2000), '\0');
    for (char& c : garbage) c = static_cast<char>(random.Index(256));
    if (trial % 2 == 0) garbage.replace(0, std::min<std::size_t>(8, garbage.size()), bytes, 0, 8);
    WriteBytes(dir / "garbage.png", garbage);
    EXPECT_THROW(ReadImageGray(dir / "garbage.png"), ParseError);
  }
}

TEST(ImageIo, BadWritesThrowAndLeaveNoFile) {
  const auto dir = testing::MakeTempDir();
  RgbImage inconsistent(4, 4);
  inconsistent.data.resize(5);
  EXPECT_THROW(WritePng(dir / "bad.png", inconsistent), InvalidInputError);
  EXPECT_THROW(WritePng(dir / "empty.png", GrayImage()), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "empty.png"));
  ExpectErrorNamingFile<IoError>(dir / "no_such_folder" / "out.png", [&] {
    WritePng(dir / "no_such_folder" / "out.png", GrayImage(2, 2));
  });
}

}  // namespace
}  // namespace markerless
