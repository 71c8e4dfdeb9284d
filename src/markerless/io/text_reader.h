// A line-oriented tokenizer for the text formats (ASF, AMC, BVH, MakeHuman, calibration files)
// that keeps the file name and line number for error messages.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace markerless {

class TextReader {
 public:
  // `path` is only used in messages; `text` is the whole file.
  TextReader(std::string text, std::string path);

  // Advances to the next line that is not blank and not a comment (lines whose first non-space
  // character is one of `comment_chars`); splits it into whitespace-separated tokens.
  // Returns false at the end of the file.
  bool NextLine(std::string_view comment_chars = "#");
  // Puts the current line back so that the next NextLine() returns it again.
  void UnreadLine();

  const std::vector<std::string>& tokens() const { return tokens_; }
  const std::string& token(std::size_t i) const;
  std::size_t NumTokens() const { return tokens_.size(); }
  std::string_view line() const { return line_; }
  std::size_t line_number() const { return line_number_; }
  const std::string& path() const { return path_; }
  bool AtEnd() const { return position_ >= text_.size(); }

  // Throws ParseError "path:line: message".
  [[noreturn]] void Fail(const std::string& message) const;
  // A finite number from token i of the current line, else ParseError naming the token.
  double Number(std::size_t i) const;
  // Parses a whole string as a finite number, else ParseError naming `what` and the text.
  double ParseNumber(std::string_view text, std::string_view what) const;
  int Integer(std::size_t i) const;
  // Fails unless the current line has at least n tokens.
  void ExpectTokens(std::size_t n, std::string_view what) const;

 private:
  std::string text_;
  std::string path_;
  std::size_t position_ = 0;
  std::size_t line_start_ = 0;
  std::size_t previous_position_ = 0;
  std::size_t previous_line_number_ = 0;
  std::size_t line_number_ = 0;
  std::string_view line_;
  std::vector<std::string> tokens_;
};

// `text` without leading and trailing spaces, tabs and carriage returns.
std::string_view TrimBlanks(std::string_view text);
// The fields of one CSV line split at every comma (no quoting), each trimmed by TrimBlanks; an
// empty line is one empty field.
std::vector<std::string_view> SplitCsvLine(std::string_view line);

}  // namespace markerless
