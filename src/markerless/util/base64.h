// Base64 (RFC 4648: the standard alphabet A-Z a-z 0-9 + /, '=' padding, no line breaks), for the
// buffers that glTF files and the viewer page embed as text.
#pragma once

#include <string>
#include <string_view>

namespace markerless {

std::string EncodeBase64(std::string_view bytes);
// False (and *bytes unspecified) on a character outside the alphabet, a length that is not a
// multiple of 4, or padding anywhere but the last two characters.
bool DecodeBase64(std::string_view text, std::string* bytes);

}  // namespace markerless
