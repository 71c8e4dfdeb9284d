#include "markerless/io/json_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <functional>
#include <string>

#include "markerless/util/error.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

// Line 1 "{", 2 options (whose "format" must not be mistaken for the top-level one), 3 format,
// 4 frames, 5 kind, 6 count, 7 "}", 8 cameras, 9 "}".
const std::string kText =
    "{\n"
    "  \"options\": {\"format\": 1},\n"
    "  \"format\": \"x\",\n"
    "  \"frames\": {\n"
    "    \"kind\": \"images\",\n"
    "    \"count\": 2.5\n"
    "  },\n"
    "  \"cameras\": [\"a\", 2]\n"
    "}\n";

// Runs `f`, expects a ParseError on `line` whose message has `detail`.
void ExpectFailure(const std::function<void()>& f, std::size_t line, const std::string& detail) {
  try {
    f();
    ADD_FAILURE() << "no error for " << detail;
  } catch (const ParseError& error) {
    EXPECT_EQ(error.line(), line) << error.what();
    EXPECT_EQ(error.path(), "a/file.json");
    EXPECT_THAT(error.what(), HasSubstr(detail));
  }
}

TEST(JsonReader, KeyLineFollowsTheDottedPath) {
  const JsonReader reader("a/file.json", kText);
  EXPECT_EQ(reader.KeyLine("format"), 3u);  // not the nested "format" on line 2
  EXPECT_EQ(reader.KeyLine("options.format"), 2u);
  EXPECT_EQ(reader.KeyLine("frames.count"), 6u);
  EXPECT_EQ(reader.KeyLine("cameras[1]"), 8u);
  EXPECT_EQ(reader.KeyLine("frames.pattern"), 4u);  // missing: the enclosing key's line
  EXPECT_EQ(reader.KeyLine("kind"), 0u);            // only nested, not at the top level
  EXPECT_EQ(reader.KeyLine("(top level)"), 0u);
}

TEST(JsonReader, ErrorsNameFileKeyLineAndValue) {
  const JsonReader reader("a/file.json", kText);
  const Json root = reader.Parse();
  const Json& frames = reader.Object(reader.Required(root, "", "frames"), "frames");
  EXPECT_EQ(reader.String(frames["kind"], "frames.kind"), "images");
  EXPECT_EQ(reader.Number(frames["count"], "frames.count"), 2.5);
  ExpectFailure([&] { reader.Integer(frames["count"], "frames.count"); }, 6,
                "a/file.json:6: key 'frames.count': expected an integer, got number 2.5");
  ExpectFailure([&] { reader.Required(frames, "frames.", "pattern"); }, 4,
                "key 'frames.pattern': is missing");
  ExpectFailure([&] { reader.String(root["cameras"][1], "cameras[1]"); }, 8,
                "key 'cameras[1]': expected a string, got number 2");
  ExpectFailure([&] { reader.CheckKeys(root, "", {"format", "frames", "cameras"}); }, 2,
                "key 'options': unknown key (known: format, frames, cameras)");
  ExpectFailure([&] { reader.Bool(root["format"], "format"); }, 3,
                "key 'format': expected true or false, got string \"x\"");
  ExpectFailure([&] { reader.Vector3(root["cameras"], "cameras"); }, 8, "expected [x, y, z]");
  ExpectFailure([&] { reader.Integer(Json(10000000000LL), "format"); }, 3, "out of range");
  ExpectFailure([&] { reader.Array(root, "(top level)"); }, 0,
                "a/file.json: key '(top level)': expected an array, got object");
}

TEST(JsonReader, MalformedJsonNamesTheLine) {
  const JsonReader reader("a/file.json", "{\n  \"a\": 1,\n  \"b\": ]\n}\n");
  ExpectFailure([&] { reader.Parse(); }, 3, "malformed JSON");
  EXPECT_EQ(JsonReader::Describe(Json(std::string(60, 'z'))).size(), 7 + 37 + 3u);
}

}  // namespace
}  // namespace markerless
