#include "markerless/io/toml_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& text) {
  try {
    ParseToml(text, "t.toml");
  } catch (const ParseError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no ParseError for: " << text;
  return "";
}

TEST(ParseToml, ReadsTheSubsetUsedByCalibrations) {
  const TomlDocument document = ParseToml(
      "# comment\n"
      "top = 1\n"
      "[cam_01]\n"
      "name = \"cam \\\"one\\\" \\u00e9\"  # trailing comment\n"
      "size = [ 1088.0, 1920.0]\n"
      "matrix = [ [ 1.5, 0.0, 2], [ 0, 1e3, -2.5E-1],\n"
      "   # comment inside an array\n"
      "   [ 0.0, 0.0, 1.0],  ]\n"
      "fisheye = false\n"
      "literal = 'C:\\path'\n"
      "\"quoted key\" = +inf\n"
      "big = 1_000\n"
      "hex = 0xff\n"
      "[ metadata ]\n"
      "adjusted = true\n"
      "error = nan\n"
      "[a.b]\n",
      "t.toml");
  ASSERT_EQ(document.tables.size(), 4u);
  EXPECT_EQ(document.tables[0].name, "");
  EXPECT_EQ(document.tables[0].Find("top")->number, 1.0);
  const TomlTable* cam = document.Find("cam_01");
  ASSERT_NE(cam, nullptr);
  EXPECT_EQ(cam->line, 3u);
  EXPECT_EQ(cam->Find("name")->string, "cam \"one\" \xc3\xa9");
  EXPECT_EQ(cam->Find("name")->line, 4u);
  const TomlValue* size = cam->Find("size");
  ASSERT_EQ(size->type, TomlValue::Type::kArray);
  ASSERT_EQ(size->array.size(), 2u);
  EXPECT_EQ(size->array[1].number, 1920.0);
  EXPECT_EQ(size->array[1].type, TomlValue::Type::kFloat);
  const TomlValue* matrix = cam->Find("matrix");
  ASSERT_EQ(matrix->array.size(), 3u);
  EXPECT_EQ(matrix->line, 6u);
  EXPECT_EQ(matrix->array[0].array[2].type, TomlValue::Type::kInteger);
  EXPECT_EQ(matrix->array[1].array[1].number, 1000.0);
  EXPECT_EQ(matrix->array[1].array[2].number, -0.25);
  EXPECT_EQ(matrix->array[2].line, 8u);
  EXPECT_EQ(cam->Find("fisheye")->type, TomlValue::Type::kBool);
  EXPECT_FALSE(cam->Find("fisheye")->boolean);
  EXPECT_EQ(cam->Find("literal")->string, "C:\\path");
  EXPECT_TRUE(std::isinf(cam->Find("quoted key")->number));
  EXPECT_EQ(cam->Find("big")->number, 1000.0);
  EXPECT_EQ(cam->Find("hex")->number, 255.0);
  EXPECT_EQ(cam->Find("absent"), nullptr);
  const TomlTable* metadata = document.Find("metadata");
  ASSERT_NE(metadata, nullptr);
  EXPECT_TRUE(metadata->Find("adjusted")->boolean);
  EXPECT_TRUE(std::isnan(metadata->Find("error")->number));
  EXPECT_NE(document.Find("a.b"), nullptr);
}

TEST(ParseToml, ErrorsNameFileAndLine) {
  // toml++ words the syntax errors; the reader adds the file and the line.
  EXPECT_THAT(ErrorOf("a = 1\nb 2\n"), HasSubstr("t.toml:2: "));
  EXPECT_THAT(ErrorOf("a = \n"), HasSubstr("t.toml:1: "));
  EXPECT_THAT(ErrorOf("a = [1,\n 2\n"), HasSubstr("t.toml:"));
  EXPECT_THAT(ErrorOf("x = 0\na = [1 2]\n"), HasSubstr("t.toml:2: "));
  EXPECT_THAT(ErrorOf("a = \"abc\n"), HasSubstr("t.toml:1: "));
  EXPECT_THAT(ErrorOf("\n\na = 1.2.3\n"), HasSubstr("t.toml:3: "));
  EXPECT_THAT(ErrorOf("a = hello\n"), HasSubstr("t.toml:1: "));
  EXPECT_THAT(ErrorOf("a = 1 2\n"), HasSubstr("t.toml:1: "));
  EXPECT_THAT(ErrorOf("[t]\na = 1\na = 2\n"), HasSubstr("t.toml:3: "));
  EXPECT_THAT(ErrorOf("[t]\n[t]\n"), HasSubstr("t.toml:2: "));
  EXPECT_THAT(ErrorOf("[t\n"), HasSubstr("t.toml:1: "));
  EXPECT_THAT(ErrorOf("a = \"\\q\"\n"), HasSubstr("t.toml:1: "));
  // What the reader itself refuses.
  EXPECT_THAT(ErrorOf("x = 1\n[[t]]\na = 1\n"), HasSubstr("t.toml:2: arrays of tables"));
  EXPECT_THAT(ErrorOf("a = [{b = 1}]\n"), HasSubstr("t.toml:1: arrays of tables"));
  EXPECT_THAT(ErrorOf("a = 1979-05-27\n"), HasSubstr("t.toml:1: dates and times"));
  EXPECT_THAT(ErrorOf("a = " + std::string(100, '[') + std::string(100, ']') + "\n"),
              HasSubstr("nested too deeply"));
}

// toml++ 3.3.0 reaches undefined behaviour on some non-ASCII characters after a value (found by
// fuzzing); non-ASCII text outside strings and comments is not TOML, and is refused first.
TEST(ParseToml, NonAsciiOnlyInStringsAndComments) {
  const TomlDocument document = ParseToml(
      "# caméra \xd0\x9a\n[\"cam \xc3\xa9\"]\nname = \"\xc3\xa9\\\"\xd0\x9a\"  # \xe3\x80\x81\n"
      "lit = '\xd0\x9a'\nmulti = \"\"\"a\n\xd0\x9a\"\"\"\nml = \'\'\'\n\xd0\x9a\'\'\'\n",
      "u.toml");
  EXPECT_EQ(document.Find("cam \xc3\xa9")->Find("name")->string, "\xc3\xa9\"\xd0\x9a");
  EXPECT_EQ(document.Find("cam \xc3\xa9")->Find("ml")->string, "\xd0\x9a");
  EXPECT_THAT(ErrorOf("[cam]\nsize = [ 96.0, 72.\xd0\x9a\n"),
              HasSubstr("t.toml:2: non-ASCII byte 0xd0 outside a string or comment"));
  EXPECT_THAT(ErrorOf("a = 1\xc2\xa1\n"), HasSubstr("t.toml:1: non-ASCII byte 0xc2"));
  EXPECT_THAT(ErrorOf("s = \"open\n\xc2\xa1 = 2\n"), HasSubstr("t.toml:2: non-ASCII"));
  // A quote inside a bare token does not start a string (toml++ reads "+++'''+++" as one bad
  // token, then checks the next character: found by fuzzing).
  EXPECT_THAT(ErrorOf("x = [[+++'''+++\xc6\x94\"\n"), HasSubstr("t.toml:1: non-ASCII byte 0xc6"));
  // An unclosed multi-line string: where toml++ reads on from is its own business (fuzzing found
  // the undefined behaviour behind one), so it is refused here.
  EXPECT_THAT(ErrorOf("[cam1]\nname = \"\"\"am1\"\ns\n\n3error = \xd0\x9d" "0\n"),
              HasSubstr("t.toml:2: a string opened here is never closed"));
  // Quoted keys, dotted keys and strings in arrays and inline tables still start strings.
  const TomlDocument quoted = ParseToml(
      "\"k \xc3\xa9\" = 1\na.\"b \xc3\xa9\" = 2\nc = [\"\xc3\xa9\",'\xc3\xa9']\n"
      "d = {e = \"\xc3\xa9\"}\n",
      "q.toml");
  EXPECT_EQ(quoted.Find("d")->Find("e")->string, "\xc3\xa9");
  // After a backslash in a basic string toml++ tests the next character with the same incomplete
  // whitespace function (fuzzing: a backslash before U+FEFC in a multi-line string).
  EXPECT_THAT(ErrorOf("[cam1]\nname = \"\"\"am1\n\n\"\\\xef\xbb\xbc\n\"\"\"\n"),
              HasSubstr("t.toml:4: a backslash before non-ASCII text"));
  EXPECT_THAT(ErrorOf("name = \"a\\\xc2\xa1\"\n"),
              HasSubstr("t.toml:1: a backslash before non-ASCII"));
  // toml++ is given ASCII only (non-ASCII in strings as \u escapes), so the same incomplete
  // whitespace test is never reached: after a line-ending backslash (valid TOML), in toml++'s
  // scan past a bad token (fuzzing: [ 96"""[c...'''\uFEFE), anywhere.
  const TomlDocument trimmed = ParseToml(
      "a = \"\"\"x \\\n\n   \xd0\x9a\"\"\"\nb = \"\"\"y \\\n   z\xd0\x9a\"\"\"\n", "l.toml");
  EXPECT_EQ(trimmed.tables[0].entries[0].second.string, "x \xd0\x9a");
  EXPECT_EQ(trimmed.tables[0].entries[1].second.string, "y z\xd0\x9a");
  EXPECT_THAT(ErrorOf("name = \"\"\"a \\  \xd0\x9a\"\"\"\n"),
              HasSubstr("t.toml:1: Error while parsing string: line-ending backslashes must be"));
  EXPECT_THROW(
      ParseToml("[cam1]\nname = \"cam1\"\nszze = [ 96\"\"\"[c''''@'''''['''\xef\xbb\xbe''''7",
                "f.toml"),
      ParseError);
  // Literal strings keep their backslashes and quotes; up to two quotes before a multi-line
  // literal string's closing three are content; text that is not UTF-8 is refused.
  const TomlDocument literal = ParseToml(
      "a = 'C:\\dir \"q\" \xc3\xa9'\nb = '''x\\\n\"\"\"y''''\nc = '''z'''''\nd = "
      "\"\xf0\x9f\x99\x82\"\n",
      "q.toml");
  EXPECT_EQ(literal.tables[0].entries[0].second.string, "C:\\dir \"q\" \xc3\xa9");
  EXPECT_EQ(literal.tables[0].entries[1].second.string, "x\\\n\"\"\"y'");
  EXPECT_EQ(literal.tables[0].entries[2].second.string, "z''");
  EXPECT_EQ(literal.tables[0].entries[3].second.string, "\xf0\x9f\x99\x82");
  EXPECT_THAT(ErrorOf("s = \"\xff\"\n"), HasSubstr("t.toml:1: not UTF-8 text (byte 0xff)"));
  EXPECT_THAT(ErrorOf("s = 'a\xc3'\n"), HasSubstr("t.toml:1: not UTF-8 text (byte 0xc3)"));
  EXPECT_THAT(ErrorOf("s = '''a''''''\n"), HasSubstr("more than five quotes"));
}

TEST(ParseToml, NestedTablesAreListedByTheirDottedNames) {
  const TomlDocument document = ParseToml(
      "[z_cam]\n"
      "size = [1, 2]\n"
      "[a.b]\n"
      "k = \"\"\"multi\nline\"\"\"\n"
      "[c]\n"
      "inline = { x = 1.5, y = 2 }\n"
      "d.e = true\n"
      "[\"quoted name\"]\n",
      "n.toml");
  std::vector<std::string> names;
  for (const TomlTable& table : document.tables) names.push_back(table.name);
  // File order, not toml++'s sorted order; "a" and "c" hold only sub-tables and are not listed
  // themselves.
  EXPECT_THAT(names, ::testing::ElementsAre("", "z_cam", "a.b", "c.inline", "c.d", "quoted name"));
  EXPECT_EQ(document.Find("a.b")->Find("k")->string, "multi\nline");
  EXPECT_EQ(document.Find("c.inline")->Find("x")->number, 1.5);
  EXPECT_TRUE(document.Find("c.d")->Find("e")->boolean);
  EXPECT_EQ(document.Find("z_cam")->line, 1u);
  EXPECT_EQ(document.Find("a.b")->line, 3u);
}

TEST(TomlFloat, RoundTripsExactly) {
  RandomStream random(3);
  for (int i = 0; i < 2000; ++i) {
    const double value = random.Normal() * std::pow(10.0, random.Uniform(-12, 12));
    const std::string text = "v = " + TomlFloat(value) + "\ns = " + TomlQuote("a\"b\\c\td") + "\n";
    const TomlDocument document = ParseToml(text, "f.toml");
    const TomlValue* v = document.tables[0].Find("v");
    EXPECT_EQ(v->number, value) << text;
    EXPECT_EQ(v->type, TomlValue::Type::kFloat);
    EXPECT_EQ(document.tables[0].Find("s")->string, "a\"b\\c\td");
  }
  EXPECT_EQ(TomlFloat(1088.0), "1088.0");
  EXPECT_EQ(TomlFloat(-0.0), "-0.0");
}

TEST(ParseToml, GarbageNeverCrashes) {
  RandomStream random(8);
  const std::string good = "[cam]\nname = \"x\"\nm = [[1.0, 2], [3, 4e-1]]\nf = false\n";
  for (int trial = 0; trial < 2000; ++trial) {
    std::string text;
    if (trial % 2 == 0) {
      text.resize(random.Index(400));
      for (char& c : text) c = static_cast<char>(random.Index(256));
    } else {
      text = good;
      for (int k = 0; k < 3; ++k)
        text[random.Index(text.size())] = "[]\"'=,#\n\\ {x0.e"[random.Index(16)];
    }
    try {
      ParseToml(text, "g.toml");
    } catch (const ParseError&) {
    }
  }
  for (std::size_t n = 0; n < good.size(); ++n) {
    try {
      ParseToml(good.substr(0, n), "g.toml");
    } catch (const ParseError&) {
    }
  }
}

}  // namespace
}  // namespace markerless
